//! `granresp bench`: the performance tracking table, printed as markdown ready to paste into
//! PERF.md (the measurements are [`granresp::bench::harness`]); `--record` appends it to the
//! benchmark history, `--plot-history` draws that history ([`granresp::bench::history`]).

use super::progress::Observer;
use anyhow::{Context, Result, ensure};
use granresp::bench::harness::{BenchOptions, Report, markdown, run_bench};
use granresp::bench::history::{check_record_path, merge_reports, plot_history, read_history, record};
use granresp::io::provenance::iso8601_utc;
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
    /// Append the run to this benchmark history CSV (one line per figure; created with its
    /// header when missing, refused before measuring when its header differs).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Measure nothing: record these `--json` reports of one binary (comma separated) as one
    /// run, each figure's min/median/max over all their samples (needs --record).
    #[arg(long, value_delimiter = ',', requires = "record", conflicts_with_all = ["json", "quick", "steps", "repeat"])]
    from_json: Vec<PathBuf>,
    /// Measure nothing: plot the step rates of this benchmark history CSV per run into
    /// `<--out>.svg` and `.png` (needs --out).
    #[arg(long, requires = "out", conflicts_with_all = ["record", "json", "quick", "steps", "repeat"])]
    plot_history: Option<PathBuf>,
    /// The figure's stem for --plot-history (e.g. docs/figures/bench_history).
    #[arg(long, requires = "plot_history")]
    out: Option<PathBuf>,
}

/// Runs `granresp bench`.
pub fn bench(a: BenchArgs) -> Result<()> {
    if let (Some(csv), Some(stem)) = (&a.plot_history, &a.out) {
        let [svg, png] = plot_history(&read_history(csv)?, stem)?;
        eprintln!("  wrote {} and {}", svg.display(), png.display());
        return Ok(());
    }
    if let Some(path) = &a.record {
        check_record_path(path)?;
    }
    if !a.from_json.is_empty() {
        let reports = a.from_json.iter().map(|p| read_report(p)).collect::<Result<Vec<Report>>>()?;
        let report = merge_reports(&reports).context("--from-json")?;
        return record_report(a.record.as_deref().expect("clap: --from-json requires --record"), &report);
    }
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
    if let Some(path) = &a.record {
        record_report(path, &report)?;
    }
    Ok(())
}

/// Appends `report` to the history `path`, recorded now, and says so on stderr.
fn record_report(path: &Path, report: &Report) -> Result<()> {
    let run = record(path, report, &iso8601_utc(std::time::SystemTime::now()))?;
    eprintln!("  recorded run {run} ({} figures, commit {}) in {}", report.rows.len(), report.commit, path.display());
    Ok(())
}

/// A report written by `granresp bench --json` (of this or an older commit).
fn read_report(path: &Path) -> Result<Report> {
    let text = std::fs::read_to_string(path).with_context(|| format!("--from-json {}: cannot read", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("--from-json {}: not a granresp bench --json report", path.display()))
}

/// The command as typed (program name shortened to `granresp`).
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::iter::once("granresp".to_string()).chain(args).collect::<Vec<_>>().join(" ")
}
