//! Responding deposited layers and writing their outputs: relax the references, choose the
//! overload points, run the study, and write `points.csv`, `ensemble.csv`, the figures and
//! `summary.json` into one directory. The physics is [`crate::response`]; this module only
//! sequences it and writes the files.

use super::{StudyObserver, claim_out_dir, thread_pool, write_json, write_text};
use crate::engine::{AnyWorld, World};
use crate::io::checkpoint;
use crate::io::ensemble_table::ensemble_csv;
use crate::io::figures::{ensemble_profiles, layer_network, response_network_of};
use crate::io::points_table::points_csv;
use crate::io::provenance::{Provenance, WithProvenance};
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::response::overload::ResponseSetup;
use crate::response::report::{PointSummary, ResponseSummary};
use crate::response::study::{AnyReference, Method, PointChoice, reference_of, run_study};
use crate::scene::Scene;
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

/// What a response study asks for (the options of `granresp respond` and `sweep`).
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseOptions {
    /// Overload `F0` in mean grain weights (None: the scene's `overload.f0`).
    pub f0_weights: Option<f64>,
    /// Depths `z/h` of the line probes (1 = the bottom).
    pub depths_over_h: Vec<f64>,
    /// Probe length rule `l = window_over_z * z`.
    pub window_over_z: f64,
    /// Overload points: surface grains about this many mean diameters apart.
    pub spacing_over_mean_d: f64,
    /// Overload exactly these grain tags instead.
    pub points: Option<Vec<u32>>,
    /// MD or the exact linear response.
    pub method: Method,
    /// Relax every MD response to rest, without the final static solve.
    pub md_to_rest: bool,
    /// Draw the figures.
    pub figures: bool,
}

impl Default for ResponseOptions {
    /// The paper's study: the scene's `F0`, four depths, `l = 0.77 z`, points `6 <D>` apart, MD.
    fn default() -> ResponseOptions {
        ResponseOptions {
            f0_weights: None,
            depths_over_h: vec![0.25, 0.5, 0.75, 1.0],
            window_over_z: PAPER_WINDOW_OVER_Z,
            spacing_over_mean_d: 6.0,
            points: None,
            method: Method::Md,
            md_to_rest: false,
            figures: true,
        }
    }
}

impl ResponseOptions {
    /// The layer's scene with the relaxation these options ask for.
    fn scene_for(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        if self.md_to_rest {
            s.overload.static_solve_quiet_tests = 0;
        }
        s
    }

    /// The checked measurement setup on layers of `scene`, and `F0` in mean weights.
    fn setup(&self, scene: &Scene) -> Result<(ResponseSetup, f64)> {
        let f0_weights = self.f0_weights.unwrap_or(scene.overload.f0);
        anyhow::ensure!(f0_weights.is_finite() && f0_weights > 0.0, "--f0: must be a number > 0, got {f0_weights}");
        anyhow::ensure!(
            self.window_over_z.is_finite() && self.window_over_z > 0.0,
            "--window-over-z: must be > 0, got {}",
            self.window_over_z
        );
        for &d in &self.depths_over_h {
            anyhow::ensure!(d > 0.0 && d <= 1.0, "--depths: each z/h must be in (0, 1], got {d}");
        }
        anyhow::ensure!(self.spacing_over_mean_d > 0.0, "--spacing: must be > 0, got {}", self.spacing_over_mean_d);
        let setup = ResponseSetup::from_weights(
            f0_weights,
            scene.mean_weight(),
            self.depths_over_h.clone(),
            self.window_over_z,
        );
        Ok((setup, f0_weights))
    }
}

/// Responds the layer checkpoint `layer` on `threads` workers into `out` (see [`respond_layers`]).
pub fn respond_checkpoint(
    layer: &Path,
    opts: &ResponseOptions,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<ResponseSummary> {
    let loaded = checkpoint::load(layer)?;
    let _lock = claim_out_dir(out)?;
    let pool = thread_pool(threads)?;
    let cmd = format!("respond --layer {}", layer.display());
    pool.install(|| {
        respond_layers(&[(layer.display().to_string(), loaded)], opts, out, &cmd, threads, provenance, observer)
    })
}

/// Fails when the summary's sum rule was violated (the run's error, after its files are written).
pub fn check_sum_rule(summary: &ResponseSummary) -> Result<()> {
    if !summary.sum_rule_ok {
        bail!(
            "sum rule violated: residual {:.2e} above overload.sum_rule_tol = {:.0e} (see summary.json, points)",
            summary.max_sum_rule_residual.max(summary.max_horizontal_residual),
            summary.sum_rule_tol
        );
    }
    Ok(())
}

/// True when `s` (a `summary.json` read back) is what [`respond_layers`] would produce for
/// these layers and options: the same scene, seeds, method, F0, depths, window and points.
pub fn summary_matches(s: &ResponseSummary, layers: &[(String, Layer)], opts: &ResponseOptions) -> bool {
    let Some(first) = layers.first() else { return false };
    s.scene == opts.scene_for(&first.1.scene)
        && s.seeds == layers.iter().map(|l| l.1.seed).collect::<Vec<_>>()
        && s.method == opts.method.name()
        && s.f0_weights == opts.f0_weights.unwrap_or(first.1.scene.overload.f0)
        && s.depths_over_h == opts.depths_over_h
        && s.window_over_z == opts.window_over_z
        && s.spacing_over_mean_d == opts.spacing_over_mean_d
        && s.requested_points == opts.points
}

/// The force-chain network of the unloaded layer and the response network of one point.
fn networks<F: crate::engine::Friction>(
    reference: &World<F>,
    loaded: &World<F>,
    tag: u32,
    out: &Path,
    title: &str,
) -> Result<()> {
    layer_network(reference, &out.join("force_network"), "force-chain network of the unloaded layer")?;
    response_network_of(reference, loaded, tag, &out.join("response_network"), title)?;
    Ok(())
}

/// The overload points that `opts` asks for on these layers.
fn point_choice(layers: &[(String, Layer)], opts: &ResponseOptions, mean_d: f64) -> Result<PointChoice> {
    Ok(match &opts.points {
        Some(t) => {
            for (name, l) in layers {
                let n = crate::with_world!(&l.world, w => w.grains().len());
                let mobile = l.scene.n_mobile();
                if let Some(bad) = t.iter().find(|&&t| t as usize >= mobile.min(n)) {
                    bail!("--points: {name}: tag {bad} is not a mobile grain (tags 0..{mobile})");
                }
            }
            PointChoice::Tags(t.clone())
        }
        None if opts.method == Method::Linear => PointChoice::AllSurface,
        None => PointChoice::Spacing(opts.spacing_over_mean_d * mean_d),
    })
}

/// Responds every layer (same scene) in the current rayon pool, writes `points.csv`,
/// `ensemble.csv`, `summary.json` and the figures into `out`, and returns the summary.
/// `command` is recorded in the summary and labels the progress; `threads` and `provenance`
/// are recorded.
pub fn respond_layers(
    layers: &[(String, Layer)],
    opts: &ResponseOptions,
    out: &Path,
    command: &str,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<ResponseSummary> {
    let start = Instant::now();
    let layers: Vec<(String, Layer)> = layers
        .iter()
        .map(|(name, l)| {
            let mut l = l.clone();
            l.scene = opts.scene_for(&l.scene);
            (name.clone(), l)
        })
        .collect();
    let layers = &layers[..];
    let first = &layers.first().context("no layer to respond")?.1;
    let (setup, f0_weights) = opts.setup(&first.scene)?;
    let label = format!("relaxing the unloaded layer{}", if layers.len() > 1 { "s" } else { "" });
    let references: Result<Vec<AnyReference>> = layers
        .par_iter()
        .enumerate()
        .map(|(k, (name, l))| {
            let r = reference_of(l, &setup, &mut |s| observer.relaxing(&label, k, s));
            r.with_context(|| format!("{name}: relaxing the unloaded layer"))
        })
        .collect::<Result<_>>();
    observer.relaxed();
    let references = references?;
    let choice = point_choice(layers, opts, first.scene.mean_diameter())?;
    let n_items = match opts.method {
        Method::Md => references.iter().map(|r| r.points(&choice).len()).sum::<usize>(),
        Method::Linear => references.len(),
    };
    observer.items(command, n_items as u64);
    let study = run_study(&references, &setup, &choice, opts.method, &|| observer.item_done());
    observer.items_done();
    let (study, linear_costs) = study?;

    write_text(&out.join("points.csv"), &points_csv(&study.points, |l| references[l].h()))?;
    write_text(&out.join("ensemble.csv"), &ensemble_csv(&study.ensemble))?;

    if opts.figures {
        let label = format!("N = {}, {} points", first.scene.n_mobile(), study.points.len());
        ensemble_profiles(&study.ensemble, out, &label)?;
        let tag = study.points.first().map(|p| p.1.tag);
        let title = |tag| format!("response to F0 = {f0_weights} <m>g on grain {tag}: black increased, grey decreased");
        match (&study.first_loaded, references.first(), tag) {
            (Some(AnyWorld::Frictional(lw)), Some(AnyReference::Frictional(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t))?
            }
            (Some(AnyWorld::Frictionless(lw)), Some(AnyReference::Frictionless(r)), Some(t)) => {
                networks(&r.world, lw, t, out, &title(t))?
            }
            _ => {}
        }
    }

    let mut summary = ResponseSummary {
        command: command.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        method: opts.method.name().to_string(),
        linear: linear_costs,
        layers: layers.iter().map(|l| l.0.clone()).collect(),
        seeds: layers.iter().map(|l| l.1.seed).collect(),
        n_grains: first.scene.n_mobile(),
        h: references.iter().map(|r| r.h()).collect(),
        h_over_mean_d: references.iter().map(|r| r.h() / first.scene.mean_diameter()).collect(),
        width: first.scene.width(),
        f0_weights,
        f0: setup.f0,
        depths_over_h: setup.depths_over_h.clone(),
        window_over_z: setup.window_over_z,
        spacing_over_mean_d: opts.spacing_over_mean_d,
        requested_points: opts.points.clone(),
        reference_steps: references.iter().map(|r| r.steps()).collect(),
        points: study.points.iter().map(|(l, p)| PointSummary::of(*l, p)).collect(),
        max_sum_rule_residual: 0.0,
        max_horizontal_residual: 0.0,
        sum_rule_tol: first.scene.overload.sum_rule_tol,
        sum_rule_ok: true,
        bottom_peak: study.bottom_peak,
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: cpu_seconds(),
        threads,
        scene: first.scene.clone(),
    };
    summary.judge();
    write_json(&out.join("summary.json"), &WithProvenance { body: &summary, provenance })?;
    Ok(summary)
}
