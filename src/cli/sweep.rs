//! `granresp sweep`: the paper's study as one command (the driver is
//! [`granresp::study::sweep`]); prints the per-size table.

use super::args::{CheckpointEvery, OutDir, TwoThreads};
use super::progress::Observer;
use super::respond::ResponseArgs;
use anyhow::{Result, bail};
use granresp::io::provenance::Provenance;
use granresp::io::sweep_file::SweepSpec;
use granresp::study::sweep::sweep as run_sweep;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SweepArgs {
    /// `paper`: N = 100, 400, 1600, 3600, 6400 with 10, 5, 5, 4, 4 realizations.
    #[arg(long, conflicts_with = "sweep")]
    preset: Option<String>,
    /// A sweep TOML: version, sizes, realizations, first_seed, scene.
    #[arg(long)]
    sweep: Option<PathBuf>,
    /// Only these sizes of the preset or file.
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    // --out receives N<size>/seed-<s>/ layers, N<size>/ responses, the collapse figures.
    #[command(flatten)]
    out: OutDir,
    #[command(flatten)]
    threads: TwoThreads,
    #[command(flatten)]
    opts: ResponseArgs,
    #[command(flatten)]
    checkpoints: CheckpointEvery,
}

/// Runs `granresp sweep`.
pub fn sweep(a: SweepArgs) -> Result<()> {
    let mut spec = match (&a.preset, &a.sweep) {
        (Some(p), None) => SweepSpec::preset(p)?,
        (None, Some(f)) => SweepSpec::read(f)?,
        _ => bail!("sweep: give --preset paper or --sweep FILE.toml"),
    };
    if let Some(only) = &a.sizes {
        spec.select_sizes(only)?;
    }
    let policy = a.checkpoints.policy()?;
    super::progress::catch_signals();
    let observer = Observer::new(a.opts.output.display.quiet);
    let mut provenance = Provenance::start(a.threads.threads);
    if let Some(f) = &a.sweep {
        provenance = provenance.with_input("sweep", f);
    }
    if let Some(f) = &spec.scene {
        provenance = provenance.with_input("scene", f);
    }
    let report = run_sweep(&spec, &a.opts.options(), policy, &a.out.out, a.threads.threads, &provenance, &observer)?;
    outln!("sweep: {:.1} s wall on {} threads", report.wall_s, report.threads);
    outln!(
        "  {:>6} {:>5} {:>6} {:>8} {:>16} {:>16} {:>9} {:>9}",
        "N",
        "real.",
        "points",
        "h/<D>",
        "peak h ds/F0",
        "FWHM/h",
        "dep. s",
        "resp. s"
    );
    for r in &report.sizes {
        let p = r.peak_or_nan();
        outln!(
            "  {:>6} {:>5} {:>6} {:>8.2} {:>7.3} +- {:<6.3} {:>7.3} +- {:<6.3} {:>9.1} {:>9.1}",
            r.n_grains,
            r.realizations,
            r.points,
            r.h_over_mean_d,
            p.peak,
            p.peak_stderr,
            p.fwhm_over_h,
            p.fwhm_stderr,
            r.deposit_wall_s,
            r.respond_wall_s
        );
    }
    Ok(())
}
