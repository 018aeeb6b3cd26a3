//! The benchmark history (`granresp bench --record FILE`, e.g. `docs/bench-history.csv`): a
//! tidy CSV with one line per (run, figure), every figure of a bench [`Report`] with its min,
//! median and max and the run's provenance (UTC time, commit, dirty flag, CPU); reports merged
//! into one run (the rounds of `tools/bench-against`); and the history's plot of the step
//! rates per commit.
//!
//! Long rather than wide because the set of figures depends on `--sizes` and `--threads`: a
//! wide file would need a new header whenever they change, while here every run of any shape
//! appends to the same file and `pandas.read_csv` + `pivot`/`groupby` reads it as it is.
//!
//! Appending is a whole-file rewrite (read, check the header, add the lines, write a temporary
//! and rename it over the file): a reader sees the old file or the new one, never half a run,
//! and the earlier lines keep their bytes.

use super::harness::{Report, STEP_FIGURE, stats};
use crate::io::atomic::write_atomic;
use crate::io::figures::history::{Track, history};
use crate::io::table::{Column, Row, append_row, col, from_csv, round_trip};
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One line of the benchmark history: one figure of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct HistoryLine {
    pub run: u64,
    pub utc: String,
    pub commit: String,
    pub dirty: Option<bool>,
    pub cpu: String,
    pub logical_cpus: usize,
    pub quick: bool,
    pub repeat: usize,
    pub layer: String,
    pub grains: usize,
    pub figure: String,
    pub threads: Option<usize>,
    pub unit: String,
    #[serde(serialize_with = "round_trip")]
    pub min: f64,
    #[serde(serialize_with = "round_trip")]
    pub median: f64,
    #[serde(serialize_with = "round_trip")]
    pub max: f64,
}

impl Row for HistoryLine {
    const FILE: &'static str = "bench-history.csv";
    const COLUMNS: &'static [Column] = &[
        col("run", "-", "the run's number in this file, 1 for the first (one run: every line of one --record)"),
        col("utc", "-", "when the run was recorded, UTC, ISO 8601 (YYYY-MM-DDThh:mm:ssZ)"),
        col(
            "commit",
            "-",
            "the commit the measured binary was built from, 7 hex digits; unknown outside a git checkout",
        ),
        col("dirty", "-", "true when tracked files differed from the commit at build time; empty when unknown"),
        col("cpu", "-", "the CPU model (/proc/cpuinfo model name)"),
        col("logical_cpus", "-", "logical CPUs of the machine"),
        col("quick", "-", "true for a --quick smoke run (very short measurements, not for comparison)"),
        col("repeat", "-", "timed runs behind min, median and max (summed over merged reports)"),
        col("layer", "-", "the bench layer, paper-N"),
        col("grains", "-", "grains of the layer, the fixed bottom included"),
        col("figure", "-", "what was measured (the bench table's measurement)"),
        col("threads", "-", "threads of the pool it ran in; empty for a figure that is not a timing"),
        col("unit", "-", "the unit of min, median and max"),
        col("min", "unit", "smallest value over the timed runs"),
        col("median", "unit", "median over the timed runs"),
        col("max", "unit", "largest value over the timed runs"),
    ];
}

/// The lines of `report` as run `run` recorded at `utc`; the report's commit `abc1234+dirty`
/// gives the commit `abc1234` and the flag true, `unknown` an empty flag.
pub fn history_lines(report: &Report, run: u64, utc: &str) -> Vec<HistoryLine> {
    let (commit, dirty) = match report.commit.strip_suffix("+dirty") {
        Some(c) => (c, Some(true)),
        None if report.commit == "unknown" => (report.commit.as_str(), None),
        None => (report.commit.as_str(), Some(false)),
    };
    report
        .rows
        .iter()
        .map(|r| HistoryLine {
            run,
            utc: utc.to_string(),
            commit: commit.to_string(),
            dirty,
            cpu: report.cpu.clone(),
            logical_cpus: report.logical_cpus,
            quick: report.quick,
            repeat: report.repeat,
            layer: r.layer.clone(),
            grains: r.grains,
            figure: r.measurement.clone(),
            threads: r.threads,
            unit: r.unit.clone(),
            min: r.min,
            median: r.median,
            max: r.max,
        })
        .collect()
}

/// Several reports of one binary (the rounds of `tools/bench-against`) as one: each figure's
/// min, median and max over the samples of every report (over the reports' own medians, mins
/// and maxes for a figure without samples, such as a speed-up), `repeat` their sum, the
/// figures in the order of their first appearance. Reports of different commits or CPUs are
/// refused.
pub fn merge_reports(reports: &[Report]) -> Result<Report> {
    let Some(first) = reports.first() else { bail!("no report to merge") };
    for r in reports {
        ensure!(r.commit == first.commit, "reports of different commits: {} and {}", first.commit, r.commit);
        ensure!(r.cpu == first.cpu, "reports of different CPUs: {} and {}", first.cpu, r.cpu);
    }
    let mut rows = Vec::new();
    let mut done = std::collections::HashSet::new();
    for row in reports.iter().flat_map(|r| &r.rows) {
        let key = (&row.layer, &row.measurement, row.threads);
        if !done.insert(key) {
            continue;
        }
        let same: Vec<_> =
            reports.iter().flat_map(|r| &r.rows).filter(|o| (&o.layer, &o.measurement, o.threads) == key).collect();
        if same.iter().all(|o| !o.samples.is_empty()) {
            rows.push(row.clone().with_samples(same.iter().flat_map(|o| o.samples.iter().copied()).collect()));
        } else {
            let mut m = row.clone();
            m.median = stats(&same.iter().map(|o| o.median).collect::<Vec<_>>()).median;
            m.min = same.iter().map(|o| o.min).fold(f64::INFINITY, f64::min);
            m.max = same.iter().map(|o| o.max).fold(f64::NEG_INFINITY, f64::max);
            m.samples.clear();
            rows.push(m);
        }
    }
    Ok(Report {
        repeat: reports.iter().map(|r| r.repeat).sum(),
        quick: reports.iter().any(|r| r.quick),
        rows,
        ..first.clone()
    })
}

/// The refusal of a history file whose first line is not [`HistoryLine::header`].
fn check_header(path: &Path, text: &str) -> Result<()> {
    let got = text.lines().next().unwrap_or("").trim_end_matches('\r');
    ensure!(
        got == HistoryLine::header(),
        "--record {}: not a bench history: its header is '{got}', expected '{}' (record into a new file)",
        path.display(),
        HistoryLine::header()
    );
    Ok(())
}

/// Checks, before anything is measured, that `path` can take a record: not a folder, its
/// folder exists, and an existing file starts with the history's header.
pub fn check_record_path(path: &Path) -> Result<()> {
    ensure!(!path.is_dir(), "--record {}: is a directory; give a file name", path.display());
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    ensure!(dir.is_dir(), "--record {}: the folder {} does not exist", path.display(), dir.display());
    if path.exists() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("--record {}: cannot read", path.display()))?;
        check_header(path, &text)?;
    }
    Ok(())
}

/// The lines of the history file `path`.
pub fn read_history(path: &Path) -> Result<Vec<HistoryLine>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    check_header(path, &text)?;
    Ok(from_csv::<HistoryLine>(&text, &path.display().to_string())?)
}

/// Appends `report` to the history file `path` as its next run (created with the header when
/// missing), recorded at `utc`; returns the run's number. The file is rewritten atomically,
/// its earlier bytes unchanged.
pub fn record(path: &Path, report: &Report, utc: &str) -> Result<u64> {
    check_record_path(path)?;
    let mut text = if path.exists() {
        std::fs::read_to_string(path).with_context(|| format!("--record {}: cannot read", path.display()))?
    } else {
        format!("{}\n", HistoryLine::header())
    };
    check_header(path, &text)?;
    let old = from_csv::<HistoryLine>(&text, &path.display().to_string())?;
    let run = old.iter().map(|l| l.run).max().unwrap_or(0) + 1;
    if !text.ends_with('\n') {
        text.push('\n');
    }
    for line in history_lines(report, run, utc) {
        append_row(&mut text, &line);
    }
    write_atomic(path, text.as_bytes()).with_context(|| format!("--record {}: cannot write", path.display()))?;
    Ok(run)
}

/// The history's figure `<stem>.svg/.png`: the step rate (M particle-steps/s, median with a
/// min-max bar) of every run that is not `--quick`, in the file's order, one line per (layer,
/// threads), the x axis labelled with each run's commit (`*` when dirty). When the runs come
/// from more than one CPU model, each model has lines of its own, named after it: a line
/// joining two machines' rates would show their difference as a change of the code. A
/// history without such a line is refused.
pub fn plot_history(lines: &[HistoryLine], stem: &Path) -> Result<[PathBuf; 2]> {
    let steps: Vec<&HistoryLine> = lines.iter().filter(|l| l.figure == STEP_FIGURE && !l.quick).collect();
    ensure!(!steps.is_empty(), "no '{STEP_FIGURE}' line of a run without --quick to plot");
    let mut runs: Vec<u64> = Vec::new();
    let mut labels = Vec::new();
    for l in &steps {
        if !runs.contains(&l.run) {
            runs.push(l.run);
            labels.push(format!("{}{}", l.commit, if l.dirty == Some(true) { "*" } else { "" }));
        }
    }
    let mut cpus: Vec<&str> = Vec::new();
    for l in &steps {
        if !cpus.contains(&l.cpu.as_str()) {
            cpus.push(&l.cpu);
        }
    }
    // Ordered by CPU model (in the order they first appear), then size, then threads.
    let mut tracks: BTreeMap<(usize, usize, &str, usize), Track> = BTreeMap::new();
    for l in &steps {
        let t = l.threads.unwrap_or(1);
        let cpu = cpus.iter().position(|&c| c == l.cpu).expect("listed");
        let on = if cpus.len() > 1 { format!(" ({})", l.cpu) } else { String::new() };
        let track = tracks.entry((cpu, l.grains, &l.layer, t)).or_insert_with(|| Track {
            label: format!("{}, {t} thread{}{on}", l.layer, if t == 1 { "" } else { "s" }),
            x: Vec::new(),
            median: Vec::new(),
            min: Vec::new(),
            max: Vec::new(),
        });
        track.x.push(runs.iter().position(|&r| r == l.run).expect("listed"));
        track.median.push(l.median);
        track.min.push(l.min);
        track.max.push(l.max);
    }
    let tracks: Vec<Track> = tracks.into_values().collect();
    let title = "granresp bench: step rate per run (median, min-max bar)";
    Ok(history(stem, title, "M particle-steps/s", &labels, &tracks)?)
}
