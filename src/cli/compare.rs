//! `granresp compare`: MD and linear responses of the same points of the same layer, and how
//! their difference grows with `F0` (the MD response contains slips; the linear one cannot).

use super::{make_out_dir, thread_pool};
use anyhow::{Context, Result};
use granresp::engine::Friction;
use granresp::figures::{Curve, profiles};
use granresp::io::checkpoint;
use granresp::io::summary::write_json;
use granresp::response::linear::linear_responses;
use granresp::response::overload::{PointResponse, Reference, ResponseSetup, respond_point};
use granresp::response::study::{AnyReference, PointChoice, reference_of};
use granresp::response::validity::rel_l2;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// A layer checkpoint written by `granresp deposit`.
    #[arg(long)]
    layer: PathBuf,
    /// Output directory (compare.json, compare.svg/.png).
    #[arg(long)]
    out: PathBuf,
    /// Overloads in mean grain weights, ascending.
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.2,1,5")]
    f0_list: Vec<f64>,
    /// Overload points (tags); default: surface grains 6 <D> apart.
    #[arg(long, value_delimiter = ',')]
    points: Option<Vec<u32>>,
    /// Depths z/h of the probes (1 = bottom).
    #[arg(long, value_delimiter = ',', default_value = "0.5,1")]
    depths: Vec<f64>,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// One F0 of the comparison.
#[derive(Serialize)]
struct Row {
    f0_weights: f64,
    depth_over_h: Vec<f64>,
    /// Mean over points of `||d sigma_zz(MD) - d sigma_zz(linear)|| / ||d sigma_zz(linear)||`, per depth.
    mean_rel_l2: Vec<f64>,
    max_rel_l2: Vec<f64>,
    md_wall_s: f64,
    linear_wall_s: f64,
}

fn delta(p: &PointResponse, d: usize) -> Vec<f64> {
    let dp = &p.depths[d];
    dp.szz_loaded.iter().zip(&dp.szz_unloaded).map(|(l, u)| l - u).collect()
}

fn compare_one<F: Friction>(
    r: &Reference<F>,
    rs: &granresp::scene::Scene,
    tags: &[u32],
    a: &CompareArgs,
) -> Result<Vec<Row>> {
    let w = rs.mean_weight();
    a.f0_list
        .iter()
        .map(|&f| {
            let setup = ResponseSetup { f0: f * w, depths_over_h: a.depths.clone(), window_over_z: 0.77 };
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
            let nd = a.depths.len();
            let diffs: Vec<Vec<f64>> = (0..nd)
                .map(|d| md.iter().zip(&lin).map(|(m, l)| rel_l2(&delta(m, d), &delta(l, d))).collect())
                .collect();
            Ok(Row {
                f0_weights: f,
                depth_over_h: a.depths.clone(),
                mean_rel_l2: diffs.iter().map(|v| v.iter().sum::<f64>() / v.len() as f64).collect(),
                max_rel_l2: diffs.iter().map(|v| v.iter().cloned().fold(0.0, f64::max)).collect(),
                md_wall_s,
                linear_wall_s,
            })
        })
        .collect()
}

pub fn compare(a: CompareArgs) -> Result<()> {
    anyhow::ensure!(!a.f0_list.is_empty(), "--f0-list: give at least one overload");
    for &f in &a.f0_list {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--f0-list: overloads must be > 0, got {f}");
    }
    for &d in &a.depths {
        anyhow::ensure!(d > 0.0 && d <= 1.0, "--depths: each z/h must be in (0, 1], got {d}");
    }
    let layer = checkpoint::load(&a.layer)?;
    make_out_dir(&a.out)?;
    let w = layer.scene.mean_weight();
    let smallest = a.f0_list.iter().cloned().fold(f64::INFINITY, f64::min) * w;
    let setup = ResponseSetup { f0: smallest, depths_over_h: a.depths.clone(), window_over_z: 0.77 };
    let pool = thread_pool(a.threads)?;
    let rows = pool.install(|| -> Result<Vec<Row>> {
        let reference = reference_of(&layer, &setup, &mut |_| {}).context("relaxing the unloaded layer")?;
        let choice = match &a.points {
            Some(t) => PointChoice::Tags(t.clone()),
            None => PointChoice::Spacing(6.0 * layer.scene.mean_diameter()),
        };
        let tags = reference.points(&choice);
        match &reference {
            AnyReference::Frictional(r) => compare_one(r, &layer.scene, &tags, &a),
            AnyReference::Frictionless(r) => compare_one(r, &layer.scene, &tags, &a),
        }
    })?;
    let curves: Vec<Curve> = a
        .depths
        .iter()
        .enumerate()
        .map(|(d, &z)| Curve {
            label: if z == 1.0 { "bottom".into() } else { format!("z = {z} h") },
            x: rows.iter().map(|r| r.f0_weights.log10()).collect(),
            y: rows.iter().map(|r| r.mean_rel_l2[d]).collect(),
            err: None,
        })
        .collect();
    profiles(
        &a.out.join("compare"),
        "MD against linear response: relative L2 difference of d sigma_zz (mean over points)",
        "log10 F0 / <m>g",
        "||MD - linear|| / ||linear||",
        &curves,
    )?;
    let jp = a.out.join("compare.json");
    write_json(&jp, &rows).with_context(|| format!("{}: cannot write", jp.display()))?;
    println!("compare {}: MD against linear response of the same points", a.layer.display());
    for r in &rows {
        let per: Vec<String> = r
            .depth_over_h
            .iter()
            .zip(r.mean_rel_l2.iter().zip(&r.max_rel_l2))
            .map(|(z, (m, x))| format!("z/h = {z}: mean {m:.3e}, max {x:.3e}"))
            .collect();
        println!(
            "  F0 = {:>6} <m>g: {} (MD {:.1} s, linear {:.3} s)",
            r.f0_weights,
            per.join("; "),
            r.md_wall_s,
            r.linear_wall_s
        );
    }
    println!("  wrote {}/{{compare.json, compare.svg, compare.png}}", a.out.display());
    Ok(())
}
