//! `granresp validate`: the paper's linearity, reversibility and additivity tests (the study
//! is [`granresp::study::validate`]); prints one line per test.

use super::args::{OutDir, TwoThreads};
use anyhow::Result;
use granresp::stress::profiles::PAPER_WINDOW_OVER_Z;
use granresp::study::validate::{ValidateOptions, validate as run_validate};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ValidateArgs {
    /// A layer checkpoint written by `granresp deposit`.
    #[arg(long)]
    layer: PathBuf,
    // --out receives validate.json, linearity.svg/.png.
    #[command(flatten)]
    out: OutDir,
    /// Overloads of the linearity test, in mean grain weights, ascending.
    #[arg(long, value_delimiter = ',', default_value = "1,2.5,5,10,20,40", allow_negative_numbers = true)]
    f0_list: Vec<f64>,
    /// Overload of the reversibility and additivity tests, in mean grain weights.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    f0: f64,
    /// Two overload points (tags) for additivity; the first is also used for linearity and
    /// reversibility. Default: the first overload point and the one half the width away.
    #[arg(long, value_delimiter = ',')]
    points: Option<Vec<u32>>,
    /// Linearity holds while the bottom response differs from the smallest F0's by less than this.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    linearity_threshold: f64,
    /// Probe length rule l = window_over_z * z.
    #[arg(long, default_value_t = PAPER_WINDOW_OVER_Z, allow_negative_numbers = true)]
    window_over_z: f64,
    #[command(flatten)]
    threads: TwoThreads,
}

/// Runs `granresp validate`.
pub fn validate(a: ValidateArgs) -> Result<()> {
    let opts = ValidateOptions {
        f0_list: a.f0_list,
        f0_weights: a.f0,
        points: a.points,
        linearity_threshold: a.linearity_threshold,
        window_over_z: a.window_over_z,
    };
    let report = run_validate(&a.layer, &opts, &a.out.out, a.threads.threads)?;
    outln!("validate {} on grains {} and {} ({:.1} s):", report.layer, report.points.0, report.points.1, report.wall_s);
    for r in &report.linearity {
        outln!(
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
        Some(f) => outln!("  linearity breaks (bottom rel. L2 > {}) at F0 = {f} <m>g", report.linearity_threshold),
        None => outln!("  linearity holds (bottom rel. L2 <= {}) over the whole list", report.linearity_threshold),
    }
    let r = &report.reversibility;
    outln!(
        "  reversibility F0 = {} <m>g: contact forces after unloading rel. L2 {:.3e} of the original, {:.3e} of the response; bottom {:.3e} of the response; slid {} while loading, {} in all",
        r.f0_weights,
        r.forces_rel_to_original,
        r.forces_rel_to_response,
        r.bottom_rel_to_response,
        r.load.slid,
        r.load_and_unload.slid
    );
    let d = &report.additivity;
    outln!(
        "  additivity F0 = {} <m>g on both: bottom rel. L2 {:.3e}, contact forces rel. L2 {:.3e}; slid {}",
        d.f0_weights,
        d.bottom_rel_l2,
        d.forces_rel_l2,
        d.events_both.slid
    );
    outln!("  wrote {}/{{validate.json, linearity.svg, linearity.png}}", a.out.out.display());
    Ok(())
}
