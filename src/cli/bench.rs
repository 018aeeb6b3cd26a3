//! `granresp bench`: the performance tracking table, printed as markdown ready to paste into
//! PERF.md (the measurements are [`granresp::bench::harness`]).

use super::progress::Observer;
use anyhow::{Context, Result, ensure};
use granresp::bench::harness::{BenchOptions, markdown, run_bench};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Directory of the cached dense static layers (`paper-N.ckpt`, seed 1). A missing layer
    /// is deposited there first (minutes for the large presets).
    #[arg(long, default_value = "target/bench-layers")]
    layers: PathBuf,
    /// Layer sizes: `N` of the `paper-N` presets (100, 400, 1600, 3600, 6400), or 25600 and
    /// 102400 (the paper-6400 layer tiled 4 and 16 times in x), comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1600, 6400])]
    sizes: Vec<usize>,
    /// Thread counts of the step and rebuild measurements, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2])]
    threads: Vec<usize>,
    /// Runs per measurement; the table gives their median, min and max [default: 5, or 3
    /// with --quick].
    #[arg(long)]
    repeat: Option<usize>,
    /// Steps per step measurement [default: calibrated so that one run takes about 1 s on
    /// the fewest threads, 0.02 s with --quick].
    #[arg(long)]
    steps: Option<u64>,
    /// Also write the results (with every sample) as JSON to this file, atomically.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Smoke run: very short measurements (checks that everything runs; not for PERF.md).
    #[arg(long)]
    quick: bool,
}

/// Runs `granresp bench`.
pub fn bench(a: BenchArgs) -> Result<()> {
    let opts = BenchOptions {
        layers: a.layers,
        sizes: a.sizes,
        threads: a.threads,
        repeat: a.repeat,
        steps: a.steps,
        quick: a.quick,
        command: command_line(),
    };
    if let Some(path) = &a.json {
        // Refused before the measurements, not after them.
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        ensure!(!path.is_dir(), "--json {}: is a directory; give a file name", path.display());
        ensure!(dir.is_dir(), "--json {}: the folder {} does not exist", path.display(), dir.display());
    }
    let report = run_bench(&opts, &Observer::new(false))?;
    out!("{}", markdown(&report));
    if let Some(path) = &a.json {
        granresp::io::summary::write_json(path, &report)
            .with_context(|| format!("{}: cannot write", path.display()))?;
        eprintln!("  wrote {}", path.display());
    }
    Ok(())
}

/// The command as typed (program name shortened to `granresp`).
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::iter::once("granresp".to_string()).chain(args).collect::<Vec<_>>().join(" ")
}
