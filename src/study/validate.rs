//! The paper's validity tests of the overload on one layer as one call: linearity in `F0`,
//! reversibility (load, unload) and additivity (two overloads), computed by
//! [`crate::response::validity`], written as `validate.json` and the figure
//! `linearity.svg/.png` (paper Fig. 3).

use super::{make_out_dir, thread_pool, write_json};
use crate::engine::AnyWorld;
use crate::io::checkpoint;
use crate::io::figures::{Curve, profiles};
use crate::response::overload::{ResponseSetup, prepare_reference};
use crate::response::surface::overload_points;
use crate::response::validity::{Additivity, LinearityRow, Reversibility, additivity, linearity, reversibility};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What the validity tests ask for (the options of `granresp validate`).
#[derive(Clone, Debug)]
pub struct ValidateOptions {
    /// Overloads of the linearity test, in mean grain weights, ascending.
    pub f0_list: Vec<f64>,
    /// Overload of the reversibility and additivity tests, in mean grain weights.
    pub f0_weights: f64,
    /// Two overload points (tags); None: the first overload point and the one half the width away.
    pub points: Option<Vec<u32>>,
    /// Linearity holds while the bottom response differs from the smallest F0's by less than this.
    pub linearity_threshold: f64,
    /// Probe length rule `l = window_over_z * z`.
    pub window_over_z: f64,
}

/// `validate.json`.
#[derive(Debug, Serialize)]
pub struct ValidateReport {
    /// The layer checkpoint.
    pub layer: String,
    /// The two overload points (tags); the first is used by linearity and reversibility.
    pub points: (u32, u32),
    /// One row per F0 of the linearity test, and the threshold it is judged by.
    pub linearity: Vec<LinearityRow>,
    /// Largest accepted `bottom_rel_l2` of a linearity row (dimensionless).
    pub linearity_threshold: f64,
    /// Smallest F0 (mean weights) whose bottom response differs by more than the threshold.
    pub linearity_breaks_at: Option<f64>,
    /// Load then unload `F0` on the first point, against the original state.
    pub reversibility: Reversibility,
    /// Both points loaded at once, against the sum of the single responses.
    pub additivity: Additivity,
    /// Wall seconds of the whole validation.
    pub wall_s: f64,
}

/// Runs the three tests on the layer checkpoint `layer` on `threads` workers and writes
/// `validate.json` and `linearity.svg/.png` into `out`.
pub fn validate(layer_path: &Path, opts: &ValidateOptions, out: &Path, threads: usize) -> Result<ValidateReport> {
    let start = Instant::now();
    anyhow::ensure!(!opts.f0_list.is_empty(), "--f0-list: give at least one overload");
    for w in opts.f0_list.windows(2) {
        anyhow::ensure!(w[0] < w[1], "--f0-list: must be ascending, got {} before {}", w[0], w[1]);
    }
    for &f in opts.f0_list.iter().chain([&opts.f0_weights]) {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--f0-list/--f0: overloads must be > 0, got {f}");
    }
    let wz = opts.window_over_z;
    anyhow::ensure!(wz.is_finite() && wz > 0.0, "--window-over-z: must be a number > 0, got {wz}");
    let threshold = opts.linearity_threshold;
    anyhow::ensure!(
        threshold.is_finite() && threshold > 0.0,
        "--linearity-threshold: must be a number > 0, got {threshold}"
    );
    let layer = checkpoint::load(layer_path)?;
    let AnyWorld::Frictional(w) = &layer.world else {
        bail!("{}: validate needs a frictional layer (contact.mu > 0)", layer_path.display());
    };
    let n = layer.scene.n_mobile() as u32;
    let given = match &opts.points {
        Some(p) if p.len() == 2 => Some((p[0], p[1])),
        Some(_) => bail!("--points: give exactly two tags"),
        None => None,
    };
    if let Some(tags) = given {
        anyhow::ensure!(
            tags.0 < n && tags.1 < n && tags.0 != tags.1,
            "--points: two different mobile grain tags below {n}, got {},{}",
            tags.0,
            tags.1
        );
    }
    make_out_dir(out)?;
    let weight = layer.scene.mean_weight();
    let smallest = opts.f0_list[0].min(opts.f0_weights);
    let setup = ResponseSetup::from_weights(smallest, weight, vec![1.0], opts.window_over_z);
    let pool = thread_pool(threads)?;
    let report = pool.install(|| -> Result<ValidateReport> {
        let reference = prepare_reference(w.clone(), &layer.scene, &setup).context("relaxing the unloaded layer")?;
        let tags = match given {
            Some(tags) => tags,
            None => {
                let pts = overload_points(
                    reference.world.grains(),
                    reference.world.width(),
                    6.0 * layer.scene.mean_diameter(),
                );
                anyhow::ensure!(pts.len() >= 2, "{}: fewer than two overload points", layer_path.display());
                (pts[0], pts[pts.len() / 2])
            }
        };
        let f0s: Vec<f64> = opts.f0_list.iter().map(|f| f * weight).collect();
        let f0 = opts.f0_weights * weight;
        let ((lin, rev), add) = rayon::join(
            || {
                rayon::join(
                    || linearity(&reference, tags.0, &f0s, weight, wz),
                    || reversibility(&reference, tags.0, f0, weight, wz),
                )
            },
            || additivity(&reference, tags, f0, weight, wz),
        );
        let linearity = lin?;
        let linearity_breaks_at =
            linearity.iter().find(|r| r.bottom_rel_l2 > opts.linearity_threshold).map(|r| r.f0_weights);
        Ok(ValidateReport {
            layer: layer_path.display().to_string(),
            points: tags,
            linearity,
            linearity_threshold: opts.linearity_threshold,
            linearity_breaks_at,
            reversibility: rev?,
            additivity: add?,
            wall_s: start.elapsed().as_secs_f64(),
        })
    })?;
    let curves: Vec<Curve> = report
        .linearity
        .iter()
        .map(|r| Curve {
            label: format!("F0 = {} <m>g", r.f0_weights),
            x: r.x_over_h.clone(),
            y: r.bottom_response.clone(),
            err: None,
        })
        .collect();
    profiles(
        &out.join("linearity"),
        &format!("linearity test on grain {}: bottom response rescaled by F0", report.points.0),
        "x / h",
        "h Δσ_zz / F0 (bottom)",
        &curves,
    )?;
    write_json(&out.join("validate.json"), &report)?;
    Ok(report)
}
