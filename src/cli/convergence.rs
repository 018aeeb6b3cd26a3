//! `granresp convergence`: error of the ensemble bottom peak, FWHM and single-point profiles
//! against run time over the time step, the ramp length and the static solve's tolerance,
//! against a reference finer than every case (the study is [`granresp::study::convergence`]);
//! prints the table.

use super::args::{Quiet, TwoThreads};
use super::progress::Observer;
use anyhow::Result;
use granresp::response::convergence::{Axis, ORDER_MARGIN};
use granresp::study::convergence::{ConvergenceOptions, run_convergence};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ConvergenceArgs {
    /// A layer checkpoint of the set (repeat for several layers of one scene); default:
    /// deposit --preset at --seeds (saved as --out/layer-SEED.ckpt).
    #[arg(long)]
    layer: Vec<PathBuf>,
    /// Preset deposited when no --layer is given [default: paper-100].
    #[arg(long)]
    preset: Option<String>,
    /// Seeds deposited when no --layer is given [default: 1].
    #[arg(long, value_delimiter = ',')]
    seeds: Vec<u64>,
    /// Output directory (convergence.csv, summary.json, convergence_peak/_fwhm.svg/.png).
    #[arg(long, default_value = "convergence-out")]
    out: PathBuf,
    /// Time steps as t_c / dt (the response runs' own is added: the layer's divided by
    /// overload.time_step_factor, t_c/12.5 by default); the reference runs at twice the largest.
    #[arg(long, value_delimiter = ',', default_value = "25,50,100", allow_negative_numbers = true)]
    steps_per_contact: Vec<f64>,
    /// Steps of the F0 ramp at the layer's time step (the scene's overload.ramp_steps is
    /// added); the reference ramps twice the longest.
    #[arg(long, value_delimiter = ',', default_value = "2500,5000,10000,20000")]
    ramp: Vec<u64>,
    /// Factors on the static solve's force tolerance (1 is added); the reference runs at the
    /// smallest.
    #[arg(long, value_delimiter = ',', default_value = "10000,1000,100,10,1", allow_negative_numbers = true)]
    static_tol: Vec<f64>,
    /// Overloaded surface grains per layer, at least W / (points + 1) apart.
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

/// `x` in three significant digits.
fn sci(x: f64) -> String {
    format!("{x:.2e}")
}

/// Runs `granresp convergence`.
pub fn convergence(a: ConvergenceArgs) -> Result<()> {
    let opts = ConvergenceOptions {
        layers: a.layer,
        preset: a.preset,
        seeds: a.seeds,
        steps_per_contact: a.steps_per_contact,
        ramp_steps: a.ramp,
        static_tol_factors: a.static_tol,
        points: a.points,
        f0_weights: a.f0,
    };
    let summary = run_convergence(&opts, &a.out, a.threads.threads, &Observer::new(a.display.quiet))?;
    let r = &summary.report;
    let points: usize = r.points.iter().map(|t| t.len()).sum();
    outln!(
        "convergence: N = {}, {} layers (seeds {:?}), {points} points, F0 = {} <m>g",
        summary.n_grains,
        r.points.len(),
        summary.seeds,
        summary.f0_weights
    );
    let b = &r.reference.bottom;
    outln!(
        "  reference ({}): peak {:.4} ± {:.4}, FWHM {:.4} ± {:.4} h (standard errors over the points)",
        r.reference_numerics,
        b.peak,
        b.peak_stderr,
        b.fwhm_over_h,
        b.fwhm_stderr
    );
    let (e, s) = (&r.reference_error, &r.statistical_error);
    outln!(
        "  the reference's own error (against {}): peak {}, FWHM {}, profile {}",
        r.check_numerics,
        sci(e.peak),
        sci(e.fwhm),
        sci(e.profile)
    );
    outln!("  statistical error of the set: peak {}, FWHM {}", sci(s.peak), sci(s.fwhm));
    outln!(
        "  {:>10} {:>8} {:>8} {:>7} {:>9} {:>10} {:>8} {:>7} {:>9} {:>9} {:>9}   orders (peak, FWHM, profile)",
        "axis",
        "value",
        "t_c/dt",
        "ramp",
        "static x",
        "steps",
        "wall s",
        "refused",
        "peak err",
        "FWHM err",
        "prof err"
    );
    let order = |p: Option<f64>| p.map_or("n/a".to_string(), |p| format!("{p:.2}"));
    for c in &r.cases {
        let m = &c.measured;
        let first = r.cases.iter().find(|d| d.axis == c.axis).is_some_and(|d| std::ptr::eq(d, c));
        let orders = if first {
            "-".to_string()
        } else {
            format!("{}, {}, {}", order(c.orders.peak), order(c.orders.fwhm), order(c.orders.profile))
        };
        outln!(
            "  {:>10} {:>8} {:>8} {:>7} {:>9} {:>10} {:>8.2} {:>7} {:>9} {:>9} {:>9}   {orders}",
            c.axis.name(),
            c.axis.value(&c.numerics),
            c.numerics.steps_per_contact,
            m.ramp_steps_run,
            c.numerics.static_tol_factor,
            m.steps,
            m.wall_s,
            m.static_refusals,
            sci(c.errors.peak),
            sci(c.errors.fwhm),
            sci(c.errors.profile)
        );
    }
    outln!(
        "  n/a (below the reference's error): an error not above {ORDER_MARGIN} x the reference's own; refused: static solves refused"
    );
    if let Some(d) = r.default_case(Axis::Dt) {
        outln!(
            "  at the defaults ({}): peak error {}, FWHM error {}, against a statistical error of {} and {}",
            r.defaults,
            sci(d.errors.peak),
            sci(d.errors.fwhm),
            sci(s.peak),
            sci(s.fwhm)
        );
    }
    let figs = if summary.figures.is_empty() { "" } else { ", convergence_peak/_fwhm.svg/.png" };
    outln!("  wrote {}/{{convergence.csv, summary.json{figs}}}", a.out.display());
    Ok(())
}
