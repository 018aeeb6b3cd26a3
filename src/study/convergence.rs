//! The convergence study as one call: the set of layers (given checkpoints, or layers of a
//! preset deposited and saved), every run of [`crate::response::convergence`], and its outputs
//! `convergence.csv`, `summary.json` and the figures `convergence_peak.svg/.png` and
//! `convergence_fwhm.svg/.png`. The runs and their errors are computed there; this module only
//! runs them and writes the files.

use super::{StudyObserver, make_out_dir, thread_pool, write_json, write_text};
use crate::io::checkpoint;
use crate::io::figures::{Axes, Curve, FigureError, profiles_on};
use crate::io::study_tables::ConvergenceLine;
use crate::io::table::to_csv;
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::response::convergence::{
    Axis, ConvergenceError, ConvergenceReport, Errors, Grid, Numerics, convergence, distinct_runs, spread_points,
};
use crate::response::overload::ResponseSetup;
use crate::scene::Scene;
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use crate::with_world;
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
    /// Layer checkpoints of the set; empty: deposit `preset` at `seeds`.
    pub layers: Vec<PathBuf>,
    /// Preset deposited when no layer is given (None: paper-100).
    pub preset: Option<String>,
    /// Seeds deposited when no layer is given (empty: seed 1).
    pub seeds: Vec<u64>,
    /// Values of `t_c / dt` (the layer's own is added).
    pub steps_per_contact: Vec<f64>,
    /// Ramp steps at the layer's time step (the scene's `overload.ramp_steps` is added).
    pub ramp_steps: Vec<u64>,
    /// Factors on the static solve's force tolerance (1 is added).
    pub static_tol_factors: Vec<f64>,
    /// Overloaded surface grains per layer.
    pub points: usize,
    /// Overload in mean grain weights (None: the scene's `overload.f0`).
    pub f0_weights: Option<f64>,
}

/// `summary.json`.
#[derive(Serialize)]
pub struct ConvergenceSummary {
    /// The command as recorded.
    pub command: String,
    /// The granresp version that wrote the summary.
    pub version: &'static str,
    /// The layers of the set (checkpoints, or the deposited ones and where they were saved).
    pub layers: Vec<String>,
    /// Seeds of the layers.
    pub seeds: Vec<u64>,
    /// Mobile grains of a layer.
    pub n_grains: usize,
    /// Overload in mean grain weights.
    pub f0_weights: f64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock seconds of the whole study.
    pub wall_s: f64,
    /// CPU seconds of the process (user + system, all threads), where known.
    pub cpu_s: Option<f64>,
    /// The reference, its error estimate, the statistical errors and the cases.
    #[serde(flatten)]
    pub report: ConvergenceReport,
    /// The scene of the layers.
    pub scene: Scene,
    /// The figures written (none when no error is above zero).
    #[serde(skip)]
    pub figures: Vec<PathBuf>,
}

fn check_list(name: &str, v: &[f64]) -> Result<()> {
    ensure!(!v.is_empty(), "{name}: give at least one value");
    for &x in v {
        ensure!(x.is_finite() && x > 0.0, "{name}: every value must be a number > 0, got {x}");
    }
    Ok(())
}

/// The given layers (read before `out` is created), with their names.
fn given_layers(paths: &[PathBuf]) -> Result<Vec<(Layer, String)>> {
    paths.iter().map(|p| Ok((checkpoint::load(p)?, p.display().to_string()))).collect()
}

/// A layer of `preset` at `seed`, deposited here and saved into `out` as `layer-<seed>.ckpt`.
fn deposited_layer(
    scene: &Scene,
    preset: &str,
    seed: u64,
    out: &Path,
    observer: &dyn StudyObserver,
) -> Result<(Layer, String)> {
    let mut layer = Layer::prepare(scene, seed)?;
    let label = format!("deposit {preset} seed {seed}");
    let run = layer.deposit(&mut |s| observer.relaxing(&label, 0, s));
    observer.relaxed();
    run?;
    let path = out.join(format!("layer-{seed}.ckpt"));
    checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok((layer, format!("{label} (saved as {})", path.display())))
}

/// The grid of `opts` around the defaults of `layer`: the response runs' `t_c / dt` (the
/// layer's, the scene's `numerics.steps_per_contact` exactly when its `dt` is automatic,
/// divided by `overload.time_step_factor`), its scene's ramp and the protocol's static
/// tolerance (factor 1).
fn grid_of(opts: &ConvergenceOptions, layer: &Layer) -> Grid {
    let ts = with_world!(&layer.world, w => *w.time_step());
    let n = &layer.scene.numerics;
    Grid {
        defaults: Numerics {
            steps_per_contact: if n.dt == 0.0 { n.steps_per_contact } else { ts.t_c / ts.dt }
                / layer.scene.overload.time_step_factor,
            ramp_steps: layer.scene.overload.ramp_steps,
            static_tol_factor: 1.0,
        },
        steps_per_contact: opts.steps_per_contact.clone(),
        ramp_steps: opts.ramp_steps.clone(),
        static_tol_factors: opts.static_tol_factors.clone(),
    }
}

/// Checks the options before anything is read or created.
fn check_options(opts: &ConvergenceOptions) -> Result<()> {
    check_list("--steps-per-contact", &opts.steps_per_contact)?;
    ensure!(!opts.ramp_steps.is_empty(), "--ramp: give at least one value");
    ensure!(opts.ramp_steps.iter().all(|&r| r >= 1), "--ramp: every value must be at least 1 step, got 0");
    check_list("--static-tol", &opts.static_tol_factors)?;
    ensure!(opts.points >= 1, "--points: must be at least 1, got 0");
    ensure!(
        opts.layers.is_empty() || (opts.preset.is_none() && opts.seeds.is_empty()),
        "--layer: give either layer checkpoints or --preset/--seeds, not both"
    );
    if let Some(f) = opts.f0_weights {
        ensure!(f.is_finite() && f > 0.0, "--f0: must be a number > 0, got {f}");
    }
    Ok(())
}

/// Runs the convergence study on `threads` workers and writes its outputs into `out`.
pub fn run_convergence(
    opts: &ConvergenceOptions,
    out: &Path,
    threads: usize,
    observer: &dyn StudyObserver,
) -> Result<ConvergenceSummary> {
    check_options(opts)?;
    let preset = opts.preset.clone().unwrap_or_else(|| DEFAULT_PRESET.to_string());
    let scene = if opts.layers.is_empty() {
        Some(Scene::preset(&preset).with_context(|| "--preset".to_string())?)
    } else {
        None
    };
    let pool = thread_pool(threads)?;
    let given = given_layers(&opts.layers)?;
    make_out_dir(out)?;
    let start = Instant::now();
    let named = match scene {
        None => given,
        Some(scene) => {
            let seeds = if opts.seeds.is_empty() { vec![DEFAULT_SEED] } else { opts.seeds.clone() };
            let deposit = |&s: &u64| pool.install(|| deposited_layer(&scene, &preset, s, out, observer));
            seeds.iter().map(deposit).collect::<Result<Vec<_>>>()?
        }
    };
    let (layers, names): (Vec<Layer>, Vec<String>) = named.into_iter().unzip();
    let first = &layers[0];
    for (l, name) in layers.iter().zip(&names).skip(1) {
        ensure!(
            l.scene == first.scene,
            "--layer {name}: its scene differs from the first layer's (a set shares one scene)"
        );
    }
    let f0_weights = opts.f0_weights.unwrap_or(first.scene.overload.f0);
    let setup = ResponseSetup::from_weights(f0_weights, first.scene.mean_weight(), vec![1.0], PAPER_WINDOW_OVER_Z);
    let tags: Vec<_> = layers.iter().map(|l| spread_points(l, opts.points)).collect();
    if let Some(i) = tags.iter().position(|t| t.is_empty()) {
        anyhow::bail!("{}: no surface grain to overload", names[i]);
    }
    let grid = grid_of(opts, first);
    let per_run: usize = tags.iter().map(|t| t.len()).sum();
    observer.items("convergence", (distinct_runs(&grid).len() * per_run) as u64);
    let report = pool.install(|| convergence(&layers, &setup, &tags, &grid, &|| observer.item_done()));
    observer.items_done();
    let report = report.map_err(|e| match e {
        e @ ConvergenceError::Scene { .. } => anyhow::anyhow!("--steps-per-contact: {e}"),
        e => e.into(),
    })?;
    write_text(&out.join("convergence.csv"), &convergence_csv(&report))?;
    let label = format!("N = {}, {} layers, {} points", first.scene.n_mobile(), layers.len(), per_run);
    let mut figures = Vec::new();
    for (q, stem) in [(Quantity::Peak, "convergence_peak"), (Quantity::Fwhm, "convergence_fwhm")] {
        if let Some(paths) = convergence_figure(&report, q, &out.join(stem), &label)? {
            figures.extend(paths);
        }
    }
    let layer_args: Vec<String> = if opts.layers.is_empty() {
        let seeds: Vec<String> = layers.iter().map(|l| l.seed.to_string()).collect();
        vec![format!("--preset {preset} --seeds {}", seeds.join(","))]
    } else {
        opts.layers.iter().map(|p| format!("--layer {}", p.display())).collect()
    };
    let summary = ConvergenceSummary {
        command: format!("convergence {}", layer_args.join(" ")),
        version: env!("CARGO_PKG_VERSION"),
        layers: names,
        seeds: layers.iter().map(|l| l.seed).collect(),
        n_grains: first.scene.n_mobile(),
        f0_weights,
        threads,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        report,
        scene: first.scene.clone(),
        figures,
    };
    write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// `convergence.csv`: one row per case.
fn convergence_csv(report: &ConvergenceReport) -> String {
    let lines: Vec<ConvergenceLine> = report
        .cases
        .iter()
        .map(|c| {
            let m = &c.measured;
            ConvergenceLine {
                axis: c.axis.name().to_string(),
                value: c.axis.value(&c.numerics),
                steps_per_contact: c.numerics.steps_per_contact,
                dt: m.dt,
                ramp_steps: m.ramp_steps_run,
                static_tol_factor: c.numerics.static_tol_factor,
                steps: m.steps,
                wall_s: m.wall_s,
                cpu_s: m.cpu_s.unwrap_or(f64::NAN),
                peak: m.bottom.peak,
                fwhm_over_h: m.bottom.fwhm_over_h,
                peak_error: c.errors.peak,
                fwhm_error: c.errors.fwhm,
                profile_error: c.errors.profile,
                peak_order: c.orders.peak,
                fwhm_order: c.orders.fwhm,
                profile_order: c.orders.profile,
                static_refusals: m.static_refusals as u64,
                max_sum_rule_residual: m.max_sum_rule_residual,
            }
        })
        .collect();
    to_csv(&lines)
}

/// A quantity of a figure.
#[derive(Clone, Copy)]
enum Quantity {
    Peak,
    Fwhm,
}

impl Quantity {
    fn of(self, e: &Errors) -> f64 {
        match self {
            Quantity::Peak => e.peak,
            Quantity::Fwhm => e.fwhm,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Quantity::Peak => "bottom peak",
            Quantity::Fwhm => "bottom FWHM",
        }
    }
}

/// A horizontal line at `y` over `[x0, x1]`, with a band `y ± band` if given.
fn level(label: String, (x0, x1): (f64, f64), y: f64, band: Option<f64>) -> Curve {
    Curve { label, x: vec![x0, x1], y: vec![y, y], err: band.map(|b| vec![b, b]) }
}

/// The figure of `q`: `log10` relative error against wall time (on a log axis when it spans a
/// decade or more), one curve per axis
/// (coarse to fine along it), the statistical error of the set as a horizontal band (its
/// half-width the standard error's own relative uncertainty `1 / sqrt(2 (n - 1))` for `n`
/// points) and the reference's own error estimate as a line. Zero errors are left out.
fn convergence_figure(
    report: &ConvergenceReport,
    q: Quantity,
    stem: &Path,
    label: &str,
) -> Result<Option<[PathBuf; 2]>, FigureError> {
    let shown =
        |a: Axis| report.cases.iter().filter(move |c| c.axis == a && q.of(&c.errors) > 0.0 && c.measured.wall_s > 0.0);
    let mut curves: Vec<Curve> = Axis::ALL
        .iter()
        .filter_map(|&a| {
            let values: Vec<String> = shown(a).map(|c| a.value(&c.numerics).to_string()).collect();
            (!values.is_empty()).then(|| Curve {
                label: format!("{}: {}", a.name(), values.join(", ")),
                x: shown(a).map(|c| c.measured.wall_s).collect(),
                y: shown(a).map(|c| q.of(&c.errors)).collect(),
                err: None,
            })
        })
        .collect();
    if curves.is_empty() {
        return Ok(None);
    }
    let xs = curves.iter().flat_map(|c| c.x.iter().copied());
    let span = xs.fold((f64::INFINITY, 0.0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let stat = q.of(&report.statistical_error);
    let n = report.reference.bottom.points as f64;
    if stat > 0.0 && n > 1.0 {
        let band = stat / (2.0 * (n - 1.0)).sqrt();
        curves.push(level(format!("statistical error of the set ({n} points)"), span, stat, Some(band)));
    }
    let own = q.of(&report.reference_error);
    if own > 0.0 {
        curves.push(level("the reference's own error (estimate)".into(), span, own, None));
    }
    let title = format!("{label}: {} error against wall time", q.name());
    // A log axis spanning less than a decade would carry no tick.
    let axes = Axes { x_log: span.1 >= 10.0 * span.0, y_log: true };
    profiles_on(stem, &title, "wall time / s", "relative error against the reference", &curves, axes).map(Some)
}
