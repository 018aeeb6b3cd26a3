//! `granresp validate`: the paper's linearity, reversibility and additivity tests.

use super::{make_out_dir, thread_pool};
use anyhow::{Context, Result, bail};
use granresp::engine::AnyWorld;
use granresp::figures::{Curve, profiles};
use granresp::io::checkpoint;
use granresp::io::summary::write_json;
use granresp::response::overload::{ResponseSetup, prepare_reference};
use granresp::response::surface::overload_points;
use granresp::response::validity::{Additivity, LinearityRow, Reversibility, additivity, linearity, reversibility};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct ValidateArgs {
    /// A layer checkpoint written by `granresp deposit`.
    #[arg(long)]
    layer: PathBuf,
    /// Output directory (validate.json, linearity.svg/.png).
    #[arg(long)]
    out: PathBuf,
    /// Overloads of the linearity test, in mean grain weights, ascending.
    #[arg(long, value_delimiter = ',', default_value = "1,2.5,5,10,20,40")]
    f0_list: Vec<f64>,
    /// Overload of the reversibility and additivity tests, in mean grain weights.
    #[arg(long, default_value_t = 5.0)]
    f0: f64,
    /// Two overload points (tags) for additivity; the first is also used for linearity and
    /// reversibility. Default: the first overload point and the one half the width away.
    #[arg(long, value_delimiter = ',')]
    points: Option<Vec<u32>>,
    /// Linearity holds while the bottom response differs from the smallest F0's by less than this.
    #[arg(long, default_value_t = 0.1)]
    linearity_threshold: f64,
    /// Probe length rule l = window_over_z * z.
    #[arg(long, default_value_t = 0.77)]
    window_over_z: f64,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = 2)]
    threads: usize,
}

/// `validate.json`.
#[derive(Serialize)]
struct ValidateReport {
    layer: String,
    points: (u32, u32),
    linearity: Vec<LinearityRow>,
    linearity_threshold: f64,
    /// Smallest F0 (mean weights) whose bottom response differs by more than the threshold.
    linearity_breaks_at: Option<f64>,
    reversibility: Reversibility,
    additivity: Additivity,
    wall_s: f64,
}

pub fn validate(a: ValidateArgs) -> Result<()> {
    let start = Instant::now();
    anyhow::ensure!(!a.f0_list.is_empty(), "--f0-list: give at least one overload");
    for w in a.f0_list.windows(2) {
        anyhow::ensure!(w[0] < w[1], "--f0-list: must be ascending, got {} before {}", w[0], w[1]);
    }
    for &f in a.f0_list.iter().chain([&a.f0]) {
        anyhow::ensure!(f.is_finite() && f > 0.0, "--f0-list/--f0: overloads must be > 0, got {f}");
    }
    let layer = checkpoint::load(&a.layer)?;
    let AnyWorld::Frictional(w) = &layer.world else {
        bail!("{}: validate needs a frictional layer (contact.mu > 0)", a.layer.display());
    };
    make_out_dir(&a.out)?;
    let weight = layer.scene.mean_weight();
    let smallest = a.f0_list[0].min(a.f0) * weight;
    let setup = ResponseSetup { f0: smallest, depths_over_h: vec![1.0], window_over_z: a.window_over_z };
    let pool = thread_pool(a.threads)?;
    let report = pool.install(|| -> Result<ValidateReport> {
        let reference = prepare_reference(w.clone(), &layer.scene, &setup).context("relaxing the unloaded layer")?;
        let tags = match &a.points {
            Some(p) if p.len() == 2 => (p[0], p[1]),
            Some(_) => bail!("--points: give exactly two tags"),
            None => {
                let pts =
                    overload_points(reference.world.grains(), layer.scene.width(), 6.0 * layer.scene.mean_diameter());
                anyhow::ensure!(pts.len() >= 2, "{}: fewer than two overload points", a.layer.display());
                (pts[0], pts[pts.len() / 2])
            }
        };
        let n = layer.scene.n_mobile() as u32;
        anyhow::ensure!(
            tags.0 < n && tags.1 < n && tags.0 != tags.1,
            "--points: two different mobile grain tags below {n}"
        );
        let f0s: Vec<f64> = a.f0_list.iter().map(|f| f * weight).collect();
        let ((lin, rev), add) = rayon::join(
            || {
                rayon::join(
                    || linearity(&reference, tags.0, &f0s, weight, a.window_over_z),
                    || reversibility(&reference, tags.0, a.f0 * weight, weight, a.window_over_z),
                )
            },
            || additivity(&reference, tags, a.f0 * weight, weight, a.window_over_z),
        );
        let linearity = lin?;
        let linearity_breaks_at =
            linearity.iter().find(|r| r.bottom_rel_l2 > a.linearity_threshold).map(|r| r.f0_weights);
        Ok(ValidateReport {
            layer: a.layer.display().to_string(),
            points: tags,
            linearity,
            linearity_threshold: a.linearity_threshold,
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
        &a.out.join("linearity"),
        &format!("linearity test on grain {}: bottom response rescaled by F0", report.points.0),
        "x / h",
        "h dsigma_zz / F0 (bottom)",
        &curves,
    )?;
    let jp = a.out.join("validate.json");
    write_json(&jp, &report).with_context(|| format!("{}: cannot write", jp.display()))?;
    println!(
        "validate {} on grains {} and {} ({:.1} s):",
        report.layer, report.points.0, report.points.1, report.wall_s
    );
    for r in &report.linearity {
        println!(
            "  linearity F0 = {:>5} <m>g: bottom rel. L2 {:.3e}, contact forces rel. L2 {:.3e}; slid {}, opened {}, closed {} ({} steps)",
            r.f0_weights,
            r.bottom_rel_l2,
            r.forces_rel_l2,
            r.events.slid,
            r.events.opened,
            r.events.closed,
            r.events.steps
        );
    }
    match report.linearity_breaks_at {
        Some(f) => println!("  linearity breaks (bottom rel. L2 > {}) at F0 = {f} <m>g", report.linearity_threshold),
        None => println!("  linearity holds (bottom rel. L2 <= {}) over the whole list", report.linearity_threshold),
    }
    let r = &report.reversibility;
    println!(
        "  reversibility F0 = {} <m>g: contact forces after unloading rel. L2 {:.3e} of the original, {:.3e} of the response; bottom {:.3e} of the response; slid {} while loading, {} in all",
        r.f0_weights,
        r.forces_rel_to_original,
        r.forces_rel_to_response,
        r.bottom_rel_to_response,
        r.load.slid,
        r.load_and_unload.slid
    );
    let d = &report.additivity;
    println!(
        "  additivity F0 = {} <m>g on both: bottom rel. L2 {:.3e}, contact forces rel. L2 {:.3e}; slid {}",
        d.f0_weights, d.bottom_rel_l2, d.forces_rel_l2, d.events_both.slid
    );
    println!("  wrote {}/{{validate.json, linearity.svg, linearity.png}}", a.out.display());
    Ok(())
}
