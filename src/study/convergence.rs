//! The convergence study as one call: the layer (a given checkpoint, or a paper-100 layer
//! deposited and saved), every case of [`crate::response::convergence`], and its outputs
//! `convergence.csv`, `convergence.json` and the figure `convergence.svg/.png`. The cases and
//! their errors are computed there; this module only runs them and writes the files.

use super::{StudyObserver, make_out_dir, thread_pool, write_json, write_text};
use crate::io::checkpoint;
use crate::io::figures::{Axes, Curve, FigureError, profiles_on};
use crate::io::study_tables::ConvergenceLine;
use crate::io::table::to_csv;
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::response::convergence::{
    CaseResult, ConvergenceError, ConvergenceReport, convergence, sorted_unique, spread_points,
};
use crate::response::overload::ResponseSetup;
use crate::scene::Scene;
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use anyhow::{Context, Result, ensure};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Preset and seed of the layer deposited when no layer is given.
const DEFAULT_PRESET: &str = "paper-100";
const DEFAULT_SEED: u64 = 1;

/// What a convergence study asks for (the options of `granresp convergence`).
#[derive(Clone, Debug)]
pub struct ConvergenceOptions {
    /// A layer checkpoint; None: deposit paper-100, seed 1, saved as `out/layer.ckpt`.
    pub layer: Option<PathBuf>,
    /// Time steps as `t_c / dt`; the largest is the reference.
    pub steps_per_contact: Vec<f64>,
    /// Factors on the response tolerances; the smallest is the reference.
    pub tolerances: Vec<f64>,
    /// Number of overloaded surface grains.
    pub points: usize,
    /// Overload in mean grain weights (None: the scene's `overload.f0`).
    pub f0_weights: Option<f64>,
}

/// `convergence.json`.
#[derive(Serialize)]
pub struct ConvergenceSummary {
    /// The command as recorded, and the crate version.
    pub command: String,
    /// The granresp version that wrote the summary.
    pub version: &'static str,
    /// The layer (a checkpoint, or the default deposited one), its seed and mobile grains.
    pub layer: String,
    /// Seed of the layer.
    pub seed: u64,
    /// Mobile grains of the layer.
    pub n_grains: usize,
    /// Overload in mean grain weights.
    pub f0_weights: f64,
    /// Workers, wall and CPU seconds of the whole study.
    pub threads: usize,
    /// Wall-clock seconds of the whole study.
    pub wall_s: f64,
    /// CPU seconds of the process (user + system, all threads), where known.
    pub cpu_s: Option<f64>,
    /// The cases, their errors and the orders in `dt`.
    #[serde(flatten)]
    pub report: ConvergenceReport,
    /// The layer's scene.
    pub scene: Scene,
    /// Whether `convergence.svg/.png` were written (not when every error is zero).
    #[serde(skip)]
    pub figure: bool,
}

fn check_list(name: &str, v: &[f64]) -> Result<()> {
    ensure!(!v.is_empty(), "{name}: give at least one value");
    for &x in v {
        ensure!(x.is_finite() && x > 0.0, "{name}: every value must be a number > 0, got {x}");
    }
    Ok(())
}

/// The given layer (read before `out` is created), or None for the default one.
fn given_layer(path: &Option<PathBuf>) -> Result<Option<(Layer, String)>> {
    path.as_ref().map(|p| Ok((checkpoint::load(p)?, p.display().to_string()))).transpose()
}

/// The default layer, deposited here and saved into `out`.
fn default_layer(out: &Path, observer: &dyn StudyObserver) -> Result<(Layer, String)> {
    let mut layer = Layer::prepare(&Scene::preset(DEFAULT_PRESET)?, DEFAULT_SEED)?;
    let label = format!("deposit {DEFAULT_PRESET} seed {DEFAULT_SEED}");
    let run = layer.deposit(&mut |s| observer.relaxing(&label, 0, s));
    observer.relaxed();
    run?;
    let path = out.join("layer.ckpt");
    checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok((layer, format!("{label} (saved as {})", path.display())))
}

/// Runs the convergence study on `threads` workers and writes its outputs into `out`.
pub fn run_convergence(
    opts: &ConvergenceOptions,
    out: &Path,
    threads: usize,
    observer: &dyn StudyObserver,
) -> Result<ConvergenceSummary> {
    check_list("--steps-per-contact", &opts.steps_per_contact)?;
    let n_steps = sorted_unique(&opts.steps_per_contact).len();
    ensure!(n_steps >= 2, "--steps-per-contact: give at least two different values (the largest is the reference)");
    check_list("--tolerances", &opts.tolerances)?;
    ensure!(opts.points >= 1, "--points: must be at least 1, got 0");
    if let Some(f) = opts.f0_weights {
        ensure!(f.is_finite() && f > 0.0, "--f0: must be a number > 0, got {f}");
    }
    let pool = thread_pool(threads)?;
    let given = given_layer(&opts.layer)?;
    make_out_dir(out)?;
    let start = Instant::now();
    let (layer, layer_name) = match given {
        Some(layer) => layer,
        None => pool.install(|| default_layer(out, observer))?,
    };
    let f0_weights = opts.f0_weights.unwrap_or(layer.scene.overload.f0);
    let setup = ResponseSetup::from_weights(f0_weights, layer.scene.mean_weight(), vec![1.0], PAPER_WINDOW_OVER_Z);
    let tags = spread_points(&layer, opts.points);
    ensure!(!tags.is_empty(), "{layer_name}: no surface grain to overload");
    observer.items("convergence", (n_steps * sorted_unique(&opts.tolerances).len() * tags.len()) as u64);
    let report = pool.install(|| {
        convergence(&layer, &setup, &tags, &opts.steps_per_contact, &opts.tolerances, &|| observer.item_done())
    });
    observer.items_done();
    let report = report.map_err(|e| match e {
        e @ ConvergenceError::Scene { .. } => anyhow::anyhow!("--steps-per-contact: {e}"),
        e => e.into(),
    })?;
    write_text(&out.join("convergence.csv"), &convergence_csv(&report))?;
    let label = format!("N = {}, {} points", layer.scene.n_mobile(), tags.len());
    let figure = convergence_figure(&report, &out.join("convergence"), &label)?.is_some();
    let summary = ConvergenceSummary {
        command: format!("convergence --layer {layer_name}"),
        version: env!("CARGO_PKG_VERSION"),
        layer: layer_name,
        seed: layer.seed,
        n_grains: layer.scene.n_mobile(),
        f0_weights,
        threads,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        report,
        scene: layer.scene.clone(),
        figure,
    };
    write_json(&out.join("convergence.json"), &summary)?;
    Ok(summary)
}

/// `convergence.csv`: one row per case.
fn convergence_csv(report: &ConvergenceReport) -> String {
    let lines: Vec<ConvergenceLine> = report
        .cases
        .iter()
        .map(|c| ConvergenceLine {
            steps_per_contact: c.steps_per_contact,
            dt: c.dt,
            tol_factor: c.tol_factor,
            error: c.error,
            wall_s: c.wall_s,
            cpu_s: c.cpu_s.unwrap_or(f64::NAN),
            steps: c.steps,
            reference_steps: c.reference_steps,
            max_sum_rule_residual: c.max_sum_rule_residual,
        })
        .collect();
    to_csv(&lines)
}

/// The figure: `log10 e` against `log10` wall time, one curve per tolerance factor (`s`
/// ascending along it, so wall time grows to the right); the reference (`e = 0`) is left out.
fn convergence_figure(
    report: &ConvergenceReport,
    stem: &Path,
    label: &str,
) -> Result<Option<[PathBuf; 2]>, FigureError> {
    let mut factors: Vec<f64> = report.cases.iter().map(|c| c.tol_factor).collect();
    factors.dedup();
    let curves: Vec<Curve> = factors
        .iter()
        .filter_map(|&f| {
            let pts: Vec<&CaseResult> =
                report.cases.iter().filter(|c| c.tol_factor == f && c.error > 0.0 && c.wall_s > 0.0).collect();
            let s: Vec<String> = pts.iter().map(|c| c.steps_per_contact.to_string()).collect();
            (!pts.is_empty()).then(|| Curve {
                label: format!("tolerances x {f}: t_c/dt = {}", s.join(", ")),
                x: pts.iter().map(|c| c.wall_s).collect(),
                y: pts.iter().map(|c| c.error).collect(),
                err: None,
            })
        })
        .collect();
    if curves.is_empty() {
        return Ok(None);
    }
    let title = format!("{label}: bottom response error against wall time");
    let axes = Axes { x_log: true, y_log: true };
    profiles_on(stem, &title, "wall time / s", "‖R − R_ref‖ / ‖R_ref‖", &curves, axes).map(Some)
}
