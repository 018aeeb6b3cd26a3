//! The sweep driver: for each size of a [`SweepSpec`], deposit its realizations (reusing the
//! checkpoints already in the output directory), respond them (reusing a size whose responses
//! are already there), and write the collapse figures (paper Fig. 4), `sweep.csv` and
//! `sweep.json`. The sweep file is [`crate::io::sweep_file`]; responding is [`super::respond`].

use super::deposit::deposited_layer;
use super::respond::{ResponseOptions, check_sum_rule, respond_layers, summary_matches};
use super::{
    CheckpointPolicy, StudyObserver, claim_out_dir, make_out_dir, read_scene, thread_pool, write_json, write_text,
};
use crate::io::ensemble_table::read_ensemble_csv;
use crate::io::figures::{Curve, profiles};
use crate::io::provenance::Provenance;
use crate::io::study_tables::SweepLine;
use crate::io::sweep_file::{SweepSpec, rows_of};
use crate::io::table::to_csv;
use crate::response::ensemble::{Component, EnsembleRow, PeakStats};
use crate::response::report::ResponseSummary;
use crate::scene::Scene;
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// One size in `sweep.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SizeReport {
    /// Mobile grains of the size.
    pub n_grains: usize,
    /// Realizations (layers) of the size, and their seeds.
    pub realizations: usize,
    /// Seeds of the realizations.
    pub seeds: Vec<u64>,
    /// Overload points over all realizations.
    pub points: usize,
    /// Mean thickness over the realizations, in mean diameters.
    pub h_over_mean_d: f64,
    /// Peak and width of the mean bottom response.
    pub bottom_peak: Option<PeakStats>,
    /// Largest sum-rule residual of any point and depth.
    pub max_sum_rule_residual: f64,
    /// Wall seconds of the depositions (or their reading) and of the responses.
    pub deposit_wall_s: f64,
    /// Wall seconds of the responses of the size.
    pub respond_wall_s: f64,
}

impl SizeReport {
    /// The bottom peak, NaN everywhere when there is none.
    pub fn peak_or_nan(&self) -> PeakStats {
        self.bottom_peak.unwrap_or(PeakStats {
            peak: f64::NAN,
            peak_stderr: f64::NAN,
            fwhm_over_h: f64::NAN,
            fwhm_stderr: f64::NAN,
            points: 0,
        })
    }
}

/// `sweep.json`: the build and invocation, and one report per size.
#[derive(Serialize)]
struct SweepJson<'a> {
    provenance: &'a Provenance,
    sizes: &'a [SizeReport],
}

/// What a sweep did.
pub struct SweepReport {
    /// One report per size, in the order of the spec.
    pub sizes: Vec<SizeReport>,
    /// Wall seconds of the whole sweep, on `threads` workers.
    pub wall_s: f64,
    /// Worker threads of the sweep.
    pub threads: usize,
}

/// `sweep.csv`: one line per size.
fn sweep_csv(reports: &[SizeReport]) -> String {
    let lines: Vec<SweepLine> = reports
        .iter()
        .map(|r| {
            let p = r.peak_or_nan();
            SweepLine {
                n_grains: r.n_grains,
                realizations: r.realizations,
                points: r.points,
                h_over_mean_d: r.h_over_mean_d,
                peak: p.peak,
                peak_stderr: p.peak_stderr,
                fwhm_over_h: p.fwhm_over_h,
                fwhm_stderr: p.fwhm_stderr,
                max_sum_rule_residual: r.max_sum_rule_residual,
                deposit_wall_s: r.deposit_wall_s,
                respond_wall_s: r.respond_wall_s,
            }
        })
        .collect();
    to_csv(&lines)
}

/// Runs the sweep `spec` with the response options `opts` on `threads` workers into `out`:
/// `out/N<size>/seed-<s>/` layers, `out/N<size>/` responses, `sweep.csv`, `sweep.json` and
/// the collapse figures, recording `provenance` in every summary. Each size's summary lines go to `observer` as notes; a size whose
/// sum rule is violated stops the sweep with an error.
pub fn sweep(
    spec: &SweepSpec,
    opts: &ResponseOptions,
    ckpt: CheckpointPolicy,
    out: &Path,
    threads: usize,
    provenance: &Provenance,
    observer: &dyn StudyObserver,
) -> Result<SweepReport> {
    let start = Instant::now();
    spec.check("sweep")?;
    let base = match &spec.scene {
        Some(p) => read_scene(p)?,
        None => Scene::default(),
    };
    // Every size's scene and the response options are checked before any work.
    let scenes = spec
        .sizes
        .iter()
        .map(|&n| {
            let mut scene = base.clone();
            let rows = rows_of(n).expect("checked");
            scene.layer.n_rows = rows;
            scene.layer.n_cols = 4 * rows;
            scene.layer.width = 0.0;
            scene.validate().with_context(|| format!("size {n}"))?;
            opts.setup(&scene)?;
            Ok(scene)
        })
        .collect::<Result<Vec<Scene>>>()?;
    let claim = claim_out_dir(out, true)?;
    let pool = thread_pool(threads)?;
    let mut reports = Vec::new();
    let mut bottoms: Vec<(usize, Vec<EnsembleRow>)> = Vec::new();
    for ((&n, &reals), scene) in spec.sizes.iter().zip(&spec.realizations).zip(&scenes) {
        let dir = out.join(format!("N{n}"));
        make_out_dir(&dir)?;
        let seeds: Vec<u64> = (0..reals as u64).map(|k| spec.first_seed + k).collect();
        let t0 = Instant::now();
        let layers = pool.install(|| {
            seeds
                .par_iter()
                .enumerate()
                .map(|(k, &seed)| deposited_layer(scene, seed, &dir.join(format!("seed-{seed}")), ckpt, k, observer))
                .collect::<Result<Vec<_>>>()
        })?;
        let deposit_wall_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let cmd = format!("sweep N = {n}");
        // A size whose responses are already in its directory (same layers, same options)
        // is not responded again: a long sweep resumes where it stopped.
        let previous: Option<ResponseSummary> = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .filter(|s| summary_matches(s, &layers, opts) && dir.join("ensemble.csv").exists());
        let (summary, respond_wall_s) = match previous {
            Some(s) => {
                observer.note(&format!("  N = {n}: responses reused from {}/summary.json", dir.display()));
                let wall = s.wall_s;
                (s, wall)
            }
            None => {
                let s = pool.install(|| {
                    respond_layers(
                        &layers,
                        opts,
                        ckpt,
                        &crate::io::dump::DumpOptions::default(),
                        &dir,
                        &cmd,
                        threads,
                        provenance,
                        observer,
                    )
                })?;
                (s, t1.elapsed().as_secs_f64())
            }
        };
        for line in summary.terminal_lines() {
            observer.note(&line);
        }
        check_sum_rule(&summary)?;
        let bottom: Vec<EnsembleRow> = read_ensemble_csv(&dir.join("ensemble.csv"))?
            .into_iter()
            .filter(|r| r.component == Component::SigmaZz)
            .collect();
        bottoms.push((n, bottom));
        reports.push(SizeReport {
            n_grains: n,
            realizations: reals,
            seeds,
            points: summary.points.len(),
            h_over_mean_d: summary.h_over_mean_d.iter().sum::<f64>() / summary.h_over_mean_d.len() as f64,
            bottom_peak: summary.bottom_peak,
            max_sum_rule_residual: summary.max_sum_rule_residual,
            deposit_wall_s,
            respond_wall_s,
        });
    }
    if opts.figures {
        collapse_figures(out, &bottoms, &opts.describe(opts.f0_weights.unwrap_or(base.overload.f0)))?;
    }
    write_text(&out.join("sweep.csv"), &sweep_csv(&reports))?;
    write_json(&out.join("sweep.json"), &SweepJson { provenance, sizes: &reports })?;
    claim.commit("sweep")?;
    Ok(SweepReport { sizes: reports, wall_s: start.elapsed().as_secs_f64(), threads })
}

/// Paper Fig. 4: bottom profiles of every size rescaled by h, and bulk profiles at z = h/2;
/// `options` (F0, probe rule, method) goes into the titles.
fn collapse_figures(out: &Path, sizes: &[(usize, Vec<EnsembleRow>)], options: &str) -> Result<()> {
    for (depth, stem, what) in [(1.0, "collapse_bottom", "bottom (z = h)"), (0.5, "collapse_bulk", "bulk (z = h/2)")] {
        let curves: Vec<Curve> = sizes
            .iter()
            .filter_map(|(n, rows)| {
                let pts: Vec<&EnsembleRow> =
                    rows.iter().filter(|r| (r.depth_over_h - depth).abs() < 1e-9 && r.mean.is_finite()).collect();
                (!pts.is_empty()).then(|| Curve {
                    label: format!("N = {n}"),
                    x: pts.iter().map(|r| r.x_over_h).collect(),
                    y: pts.iter().map(|r| r.mean).collect(),
                    err: Some(pts.iter().map(|r| if r.stderr.is_finite() { r.stderr } else { 0.0 }).collect()),
                })
            })
            .collect();
        if curves.is_empty() {
            continue;
        }
        profiles(
            &out.join(stem),
            &format!("h Δσ_zz / F0 at the {what} (mean ± s.e.), {options}"),
            "x / h",
            "h Δσ_zz / F0",
            &curves,
        )?;
    }
    Ok(())
}
