//! `granresp convergence`: error of the bottom response against wall time over time steps and
//! equilibrium tolerances (the study is [`granresp::study::convergence`]); prints the table.

use super::args::{Quiet, TwoThreads};
use super::progress::Observer;
use anyhow::Result;
use granresp::study::convergence::{ConvergenceOptions, run_convergence};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// A layer checkpoint written by `granresp deposit`; default: deposit paper-100, seed 1
    /// (saved as --out/layer.ckpt).
    #[arg(long)]
    layer: Option<PathBuf>,
    /// Output directory (convergence.csv, convergence.json, convergence.svg/.png).
    #[arg(long, default_value = "convergence-out")]
    out: PathBuf,
    /// Time steps as t_c / dt; the largest is the reference.
    #[arg(long, value_delimiter = ',', default_value = "12.5,25,50,100,200", allow_negative_numbers = true)]
    steps_per_contact: Vec<f64>,
    /// Factors on the response's equilibrium tolerances (bottom force, sum rule, kinetic
    /// energy); the smallest is the reference.
    #[arg(long, value_delimiter = ',', default_value = "10,1,0.1", allow_negative_numbers = true)]
    tolerances: Vec<f64>,
    /// Number of overloaded surface grains, at least W / (points + 1) apart.
    #[arg(long, default_value_t = 3)]
    points: usize,
    /// Overload F0 in mean grain weights (default: the scene's overload.f0).
    #[arg(long, allow_negative_numbers = true)]
    f0: Option<f64>,
    #[command(flatten)]
    threads: TwoThreads,
    #[command(flatten)]
    display: Quiet,
}

/// Runs `granresp convergence`.
pub fn convergence(a: ConvergenceArgs) -> Result<()> {
    let opts = ConvergenceOptions {
        layer: a.layer,
        steps_per_contact: a.steps_per_contact,
        tolerances: a.tolerances,
        points: a.points,
        f0_weights: a.f0,
    };
    let summary = run_convergence(&opts, &a.out, a.threads.threads, &Observer::new(a.display.quiet))?;
    let report = &summary.report;
    outln!(
        "convergence {}: N = {}, {} points {:?}, F0 = {} <m>g, reference t_c/dt = {} at tolerances x {}",
        summary.layer,
        summary.n_grains,
        report.points.len(),
        report.points,
        summary.f0_weights,
        report.reference_steps_per_contact,
        report.reference_tol_factor
    );
    outln!(
        "  {:>8} {:>11} {:>6} {:>10} {:>8} {:>8} {:>10}",
        "t_c/dt",
        "dt",
        "tol x",
        "error",
        "wall s",
        "cpu s",
        "steps"
    );
    for c in &report.cases {
        outln!(
            "  {:>8} {:>11.4e} {:>6} {:>10.3e} {:>8.2} {:>8} {:>10}",
            c.steps_per_contact,
            c.dt,
            c.tol_factor,
            c.error,
            c.wall_s,
            c.cpu_s.map_or("-".into(), |t| format!("{t:.2}")),
            c.steps
        );
    }
    let show = |p: Option<f64>| p.map_or("-".to_string(), |p| format!("{p:.2}"));
    for o in &report.orders {
        outln!(
            "  order in dt, tolerances x {}, t_c/dt {} -> {}: {} against the reference, {} from successive differences",
            o.tol_factor,
            o.from_steps_per_contact,
            o.to_steps_per_contact,
            show(o.against_reference),
            show(o.successive)
        );
    }
    let fig = if summary.figure { ", convergence.svg, convergence.png" } else { "" };
    outln!("  wrote {}/{{convergence.csv, convergence.json{fig}}}", a.out.display());
    Ok(())
}
