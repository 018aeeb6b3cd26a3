//! MD against linear responses of the same points of the same layer, for several `F0` (the
//! MD response contains slips, the linear one cannot): the relative L2 difference of
//! `d sigma_zz` per depth, written as `compare.json` and the figure `compare.svg/.png`. The
//! responses are [`crate::response`]'s; this module only runs them, compares and writes files.

use super::respond::check_points;
use super::{make_out_dir, thread_pool, write_json};
use crate::engine::Friction;
use crate::io::checkpoint;
use crate::io::figures::{Axes, Curve, profiles_on};
use crate::response::linear::linear_responses;
use crate::response::overload::{PointResponse, Reference, ResponseSetup, respond_point};
use crate::response::study::{AnyReference, PointChoice, reference_of};
use crate::response::validity::rel_l2;
use crate::scene::Scene;
use crate::stress::profiles::PAPER_WINDOW_OVER_Z;
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What a comparison asks for (the options of `granresp compare`).
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// Overloads in mean grain weights.
    pub f0_list: Vec<f64>,
    /// Overload points (tags); None: surface grains 6 `<D>` apart.
    pub points: Option<Vec<u32>>,
    /// Depths `z/h` of the probes (1 = bottom).
    pub depths_over_h: Vec<f64>,
}

/// One `F0` of the comparison (a row of `compare.json`).
#[derive(Clone, Debug, Serialize)]
pub struct CompareRow {
    /// Overload in mean grain weights.
    pub f0_weights: f64,
    /// The probe depths `z/h` of the per-depth columns.
    pub depth_over_h: Vec<f64>,
    /// Mean over points of `||d sigma_zz(MD) - d sigma_zz(linear)|| / ||d sigma_zz(linear)||`, per depth.
    pub mean_rel_l2: Vec<f64>,
    /// The largest of the same over points, per depth.
    pub max_rel_l2: Vec<f64>,
    /// Wall seconds of the MD responses and of the linear solve.
    pub md_wall_s: f64,
    /// Wall seconds of the linear solve of every point.
    pub linear_wall_s: f64,
}

/// `d sigma_zz` of a point at depth index `d`.
fn delta(p: &PointResponse, d: usize) -> Vec<f64> {
    let dp = &p.depths[d];
    dp.szz_loaded.iter().zip(&dp.szz_unloaded).map(|(l, u)| l - u).collect()
}

/// The rows of one reference, in the current rayon pool.
fn compare_one<F: Friction>(
    r: &Reference<F>,
    rs: &Scene,
    tags: &[u32],
    opts: &CompareOptions,
) -> Result<Vec<CompareRow>> {
    let w = rs.mean_weight();
    opts.f0_list
        .iter()
        .map(|&f| {
            let setup = ResponseSetup::from_weights(f, w, opts.depths_over_h.clone(), PAPER_WINDOW_OVER_Z);
            let t0 = Instant::now();
            let md: Vec<PointResponse> = tags
                .par_iter()
                .map(|&t| respond_point(r, &setup, t).map(|x| x.0))
                .collect::<Result<_, _>>()
                .context("MD response")?;
            let md_wall_s = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let (lin, _) = linear_responses(r, &setup, tags).context("linear response")?;
            let linear_wall_s = t1.elapsed().as_secs_f64();
            let diffs: Vec<Vec<f64>> = (0..opts.depths_over_h.len())
                .map(|d| md.iter().zip(&lin).map(|(m, l)| rel_l2(&delta(m, d), &delta(l, d))).collect())
                .collect();
            Ok(CompareRow {
                f0_weights: f,
                depth_over_h: opts.depths_over_h.clone(),
                mean_rel_l2: diffs.iter().map(|v| v.iter().sum::<f64>() / v.len() as f64).collect(),
                max_rel_l2: diffs.iter().map(|v| v.iter().cloned().fold(0.0, f64::max)).collect(),
                md_wall_s,
                linear_wall_s,
            })
        })
        .collect()
}

/// Compares MD and linear responses of the layer checkpoint `layer_path` on `threads` workers and
/// writes `compare.json` and `compare.svg/.png` into `out`.
pub fn compare(layer_path: &Path, opts: &CompareOptions, out: &Path, threads: usize) -> Result<Vec<CompareRow>> {
    anyhow::ensure!(!opts.f0_list.is_empty(), "--f0-list: give at least one overload");
    for &f in &opts.f0_list {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--f0-list: overloads must be > 0, got {f}");
    }
    for &d in &opts.depths_over_h {
        anyhow::ensure!(d > 0.0 && d <= 1.0, "--depths: each z/h must be in (0, 1], got {d}");
    }
    let layers = vec![(layer_path.display().to_string(), checkpoint::load(layer_path)?)];
    if let Some(tags) = &opts.points {
        check_points(tags, &layers)?;
    }
    let layer = &layers[0].1;
    make_out_dir(out)?;
    let smallest = opts.f0_list.iter().cloned().fold(f64::INFINITY, f64::min);
    let setup = ResponseSetup::from_weights(
        smallest,
        layer.scene.mean_weight(),
        opts.depths_over_h.clone(),
        PAPER_WINDOW_OVER_Z,
    );
    let pool = thread_pool(threads)?;
    let (rows, n_points) = pool.install(|| -> Result<(Vec<CompareRow>, usize)> {
        let reference = reference_of(layer, &setup, &mut |_| {}).context("relaxing the unloaded layer")?;
        let choice = match &opts.points {
            Some(t) => PointChoice::Tags(t.clone()),
            None => PointChoice::Spacing(6.0 * layer.scene.mean_diameter()),
        };
        let tags = reference.points(&choice);
        let rows = match &reference {
            AnyReference::Frictional(r) => compare_one(r, &layer.scene, &tags, opts),
            AnyReference::Frictionless(r) => compare_one(r, &layer.scene, &tags, opts),
        }?;
        Ok((rows, tags.len()))
    })?;
    let curves: Vec<Curve> = opts
        .depths_over_h
        .iter()
        .enumerate()
        .map(|(d, &z)| Curve {
            label: if z == 1.0 { "bottom".into() } else { format!("z = {z} h") },
            x: rows.iter().map(|r| r.f0_weights).collect(),
            y: rows.iter().map(|r| r.mean_rel_l2[d]).collect(),
            err: None,
        })
        .collect();
    // Log axes; a zero difference (identical responses) cannot be drawn on a log y axis.
    let y_log = curves.iter().all(|c| c.y.iter().all(|&y| y > 0.0));
    profiles_on(
        &out.join("compare"),
        &format!("MD − linear: relative L2 of Δσ_zz, mean over {n_points} points, l = 0.77 z"),
        "F0 / <m> g",
        "‖MD − linear‖ / ‖linear‖",
        &curves,
        Axes { x_log: true, y_log },
    )?;
    write_json(&out.join("compare.json"), &rows)?;
    Ok(rows)
}
