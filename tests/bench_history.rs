//! The benchmark history: `granresp bench --record FILE` creates the CSV with its header and
//! appends one run (one line per figure) keeping the earlier bytes, with the commit, dirty
//! flag and CPU of the run; `--from-json` records reports of earlier runs as one run (min,
//! median and max over all their samples); a file with another header, a folder or a missing
//! folder is refused before anything is measured; `--plot-history` draws one series per
//! (size, threads) with one point per run. `tools/bench-against` has one ignored test (it
//! builds a second tree).

mod common;

use common::{assert_refused, granresp};
use std::collections::BTreeMap;
use std::path::Path;

/// The history's header, as the README documents it.
const HEADER: &str =
    "run,utc,commit,dirty,cpu,logical_cpus,quick,repeat,layer,grains,figure,threads,unit,min,median,max";

/// The lines of a history as maps from column to field.
fn lines(text: &str) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let names: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| names.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn num(line: &BTreeMap<String, String>, col: &str) -> f64 {
    line[col].parse().unwrap_or_else(|_| panic!("{col} of {line:?}"))
}

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

/// `git <args>` in this checkout, None where git is missing.
fn git(args: &[&str]) -> Option<String> {
    let o = std::process::Command::new("git").args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

#[test]
fn a_record_creates_the_history_and_the_next_appends_keeping_the_earlier_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (layers, hist, json) = (dir.path().join("layers"), dir.path().join("h.csv"), dir.path().join("b.json"));
    let o = granresp(&[
        "bench",
        "--quick",
        "--sizes",
        "100",
        "--threads",
        "1",
        "--layers",
        &s(&layers),
        "--record",
        &s(&hist),
        "--json",
        &s(&json),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first = std::fs::read_to_string(&hist).unwrap();
    assert_eq!(first.lines().next(), Some(HEADER));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = report["rows"].as_array().unwrap();
    let run1 = lines(&first);
    assert_eq!(run1.len(), rows.len(), "one line per figure of the report");
    // Every figure of the report, with its numbers.
    for (line, row) in run1.iter().zip(rows) {
        assert_eq!(line["run"], "1");
        assert_eq!(line["figure"], row["measurement"].as_str().unwrap());
        assert_eq!(line["layer"], "paper-100");
        assert_eq!(line["threads"], row["threads"].as_u64().map_or(String::new(), |t| t.to_string()));
        for k in ["min", "median", "max"] {
            assert_eq!(num(line, k), row[k].as_f64().unwrap(), "{k} of {line:?}");
        }
        assert_eq!(line["quick"], "true");
        assert_eq!(line["repeat"], "3");
    }
    assert!(run1.iter().any(|l| l["figure"] == "step (World::run)" && l["threads"] == "1"));
    // Provenance: ISO 8601 UTC time, the build's commit and dirty flag, the CPU model.
    let utc = &run1[0]["utc"];
    assert!(utc.len() == 20 && &utc[10..11] == "T" && utc.ends_with('Z'), "{utc}");
    if let Some(head) = git(&["rev-parse", "HEAD"]) {
        assert_eq!(run1[0]["commit"], head[..7], "the binary's commit is not HEAD (stale build?)");
    }
    assert!(["true", "false"].contains(&run1[0]["dirty"].as_str()), "{:?}", run1[0]["dirty"]);
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    if let Some(model) = cpuinfo.lines().find(|l| l.starts_with("model name")) {
        assert_eq!(run1[0]["cpu"], model.split_once(':').unwrap().1.trim());
    }

    // The same report recorded again (twice over, as one run) is run 2, after the first bytes.
    let o = granresp(&["bench", "--record", &s(&hist), "--from-json", &format!("{},{}", s(&json), s(&json))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let second = std::fs::read_to_string(&hist).unwrap();
    assert!(second.starts_with(&first), "the earlier lines changed");
    let run2: Vec<_> = lines(&second).into_iter().skip(run1.len()).collect();
    assert_eq!(run2.len(), run1.len());
    for (a, b) in run1.iter().zip(&run2) {
        assert_eq!(b["run"], "2");
        assert_eq!(b["repeat"], "6", "3 runs from each report");
        // The same samples twice: the same min, median and max.
        for k in ["commit", "dirty", "cpu", "figure", "threads", "min", "median", "max"] {
            assert_eq!(a[k], b[k], "{k}");
        }
    }
}

/// A bench report as written by `--json` (the form of the first commit that had it).
fn report(commit: &str, step: &[f64], speedup: (f64, f64, f64)) -> String {
    let samples: Vec<String> = step.iter().map(|v| format!("{v:?}")).collect();
    format!(
        r#"{{"date": "2026-12-12", "commit": "{commit}", "cpu": "Test CPU, 2 GHz", "logical_cpus": 2,
  "target_features": ["avx2"], "load_average": "0.5 0.5 0.5", "command": "granresp bench", "repeat": {},
  "quick": false, "rows": [
  {{"layer": "paper-1600", "grains": 1680, "measurement": "step (World::run)", "threads": 2, "median": 0.0,
    "min": 0.0, "max": 0.0, "unit": "M particle-steps/s", "notes": "", "samples": [{}]}},
  {{"layer": "paper-1600", "grains": 1680, "measurement": "step speed-up, 2 over 1 thread", "threads": 2,
    "median": {}, "min": {}, "max": {}, "unit": "x", "notes": "", "samples": []}}]}}"#,
        step.len(),
        samples.join(", "),
        speedup.0,
        speedup.1,
        speedup.2
    )
}

#[test]
fn reports_recorded_as_one_run_give_min_median_max_over_all_their_samples() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c, hist) =
        (dir.path().join("a.json"), dir.path().join("b.json"), dir.path().join("c.json"), dir.path().join("h.csv"));
    std::fs::write(&a, report("abc1234+dirty", &[10.0, 12.0, 11.0], (1.75, 1.7, 1.9))).unwrap();
    std::fs::write(&b, report("abc1234+dirty", &[14.0, 9.0], (1.25, 1.0, 2.0))).unwrap();
    std::fs::write(&c, report("def5678", &[1.0], (1.0, 1.0, 1.0))).unwrap();
    let o = granresp(&["bench", "--record", &s(&hist), "--from-json", &format!("{},{}", s(&a), s(&b))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&hist).unwrap();
    let l = lines(&text);
    assert_eq!(l.len(), 2);
    // Pooled samples 9, 10, 11, 12, 14.
    assert_eq!((num(&l[0], "min"), num(&l[0], "median"), num(&l[0], "max")), (9.0, 11.0, 14.0));
    // Without samples: the median of the medians, the least min, the largest max.
    assert_eq!((num(&l[1], "min"), num(&l[1], "median"), num(&l[1], "max")), (1.0, 1.5, 2.0));
    for line in &l {
        assert_eq!((line["commit"].as_str(), line["dirty"].as_str()), ("abc1234", "true"));
        assert_eq!((line["repeat"].as_str(), line["quick"].as_str()), ("5", "false"));
        assert_eq!(line["cpu"], "Test CPU, 2 GHz");
    }
    assert_eq!(text.lines().nth(1).unwrap().split(',').nth(4), Some("\"Test CPU"), "a comma is quoted");
    // Reports of two commits are not one run; nothing is appended.
    let o = granresp(&["bench", "--record", &s(&hist), "--from-json", &format!("{},{}", s(&a), s(&c))]);
    assert_refused(&o, &["abc1234+dirty", "def5678"]);
    assert_eq!(std::fs::read_to_string(&hist).unwrap(), text);
}

#[test]
fn a_bad_record_path_is_refused_before_anything_is_measured() {
    let dir = tempfile::tempdir().unwrap();
    let layers = dir.path().join("layers");
    let hist = dir.path().join("other.csv");
    std::fs::write(&hist, "a,b\n1,2\n").unwrap();
    let missing = dir.path().join("no").join("h.csv");
    for (path, named) in [
        (&hist, &["--record", "other.csv", "header"][..]),
        (&dir.path().to_path_buf(), &["--record", "is a directory"][..]),
        (&missing, &["--record", "does not exist"][..]),
    ] {
        let o = granresp(&["bench", "--quick", "--sizes", "100", "--layers", &s(&layers), "--record", &s(path)]);
        assert_refused(&o, named);
        assert!(o.stdout.is_empty(), "a table was printed");
        assert!(!layers.exists(), "a layer was deposited before the refusal");
    }
    assert_eq!(std::fs::read_to_string(&hist).unwrap(), "a,b\n1,2\n", "the foreign file changed");
    let json = dir.path().join("r.json");
    std::fs::write(&json, report("abc1234", &[1.0], (1.0, 1.0, 1.0))).unwrap();
    assert_refused(&granresp(&["bench", "--record", &s(&hist), "--from-json", &s(&json)]), &["other.csv"]);
}

/// One line of a history file, CPU model "Test CPU", min `m - 1` and max `m + 2`.
#[allow(clippy::too_many_arguments)]
fn line(
    run: u32,
    commit: &str,
    dirty: &str,
    quick: &str,
    layer: &str,
    grains: u32,
    figure: &str,
    t: u32,
    m: f64,
) -> String {
    format!(
        "{run},2026-12-16T10:00:0{run}Z,{commit},{dirty},Test CPU,2,{quick},5,{layer},{grains},{figure},{t},u,{},{m},{}\n",
        m - 1.0,
        m + 2.0
    )
}

/// The circles of a history SVG: the markers, filled (one per point and one per legend entry),
/// by fill colour; and the error bars' open circles at the medians (one per point), by stroke.
fn circles_by_colour(svg: &str) -> (BTreeMap<String, usize>, BTreeMap<String, usize>) {
    let attr = |tag: &str, name: &str| {
        tag.split(&format!(" {name}=\"")).nth(1).unwrap().split('"').next().unwrap().to_string()
    };
    let (mut markers, mut bars): (BTreeMap<String, usize>, BTreeMap<String, usize>) = Default::default();
    for tag in svg.split("<circle").skip(1) {
        match attr(tag, "fill").as_str() {
            "none" => *bars.entry(attr(tag, "stroke")).or_default() += 1,
            fill => *markers.entry(fill.to_string()).or_default() += 1,
        }
    }
    (markers, bars)
}

/// Writes `text` as the history `csv` and plots it with `granresp bench --plot-history` into
/// `bench_history.svg` and `.png` beside it; checks that both were written and returns the SVG.
fn plotted(csv: &Path, text: &str) -> String {
    std::fs::write(csv, text).unwrap();
    let stem = csv.with_file_name("bench_history");
    let o = granresp(&["bench", "--plot-history", &s(csv), "--out", &s(&stem)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(stem.with_extension("png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::read_to_string(stem.with_extension("svg")).unwrap()
}

#[test]
fn the_history_plot_draws_each_cpu_model_apart() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("h.csv");
    let step = "step (World::run)";
    let mut text = format!("{HEADER}\n");
    text += &line(1, "c111111", "false", "false", "paper-100", 120, step, 1, 30.0);
    text += &line(2, "c222222", "false", "false", "paper-100", 120, step, 1, 31.0);
    text += &line(3, "c333333", "false", "false", "paper-100", 120, step, 1, 15.0).replace("Test CPU", "Other CPU");
    let svg = plotted(&csv, &text);
    let mut counts: Vec<usize> = circles_by_colour(&svg).0.values().copied().collect();
    counts.sort();
    assert_eq!(counts, [2, 3], "one series of 2 points on Test CPU, one of 1 on Other CPU");
    for label in ["paper-100, 1 thread (Test CPU)", "paper-100, 1 thread (Other CPU)"] {
        assert!(svg.lines().any(|l| l.trim() == label), "no text {label} in the SVG");
    }
}

#[test]
fn the_history_plot_has_one_series_per_size_and_thread_count_and_one_point_per_run() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("h.csv");
    let step = "step (World::run)";
    let mut text = format!("{HEADER}\n");
    text += &line(1, "c111111", "false", "false", "paper-100", 120, step, 1, 30.0);
    text += &line(1, "c111111", "false", "false", "paper-100", 120, step, 2, 50.0);
    text += &line(1, "c111111", "false", "false", "paper-400", 440, step, 1, 35.0);
    text += &line(1, "c111111", "false", "false", "paper-400", 440, "neighbour rebuild", 1, 0.3);
    // A quick run is left out.
    text += &line(2, "qqqqqqq", "false", "true", "paper-100", 120, step, 1, 5.0);
    text += &line(3, "c333333", "false", "false", "paper-100", 120, step, 1, 32.0);
    text += &line(3, "c333333", "false", "false", "paper-400", 440, step, 1, 36.0);
    text += &line(4, "c444444", "true", "false", "paper-100", 120, step, 1, 31.0);
    let svg = plotted(&csv, &text);
    let stem = dir.path().join("bench_history");
    // One marker colour per series, and the bars in the same colour.
    let (markers, bars) = circles_by_colour(&svg);
    let mut counts: Vec<usize> = markers.values().copied().collect();
    counts.sort();
    assert_eq!(
        counts,
        [2, 3, 4],
        "paper-100 on 2 threads: 1 point, paper-400 on 1: 2, paper-100 on 1: 3 ({markers:?})"
    );
    assert_eq!(bars, markers.iter().map(|(c, n)| (c.clone(), n - 1)).collect(), "one bar per point");
    // Every text of the SVG is a line of its own between its tags.
    for label in
        ["paper-100, 1 thread", "paper-100, 2 threads", "paper-400, 1 thread", "c111111", "c333333", "c444444*"]
    {
        assert!(svg.lines().any(|l| l.trim() == label), "no text {label} in the SVG");
    }
    assert!(!svg.contains("qqqqqqq"), "the quick run is plotted");
    // A history with no step rate outside quick runs has nothing to plot.
    std::fs::write(&csv, format!("{HEADER}\n{}", line(1, "c1", "false", "true", "paper-100", 120, step, 1, 5.0)))
        .unwrap();
    assert_refused(&granresp(&["bench", "--plot-history", &s(&csv), "--out", &s(&stem)]), &["--quick"]);
}

/// `tools/bench-against HEAD~1` builds the parent commit in a temporary worktree and runs
/// both benches interleaved (minutes: a whole second build). Run by hand with
/// `cargo test --release --test bench_history -- --ignored`.
#[test]
#[ignore]
fn bench_against_the_parent_commit_prints_a_ratio_per_figure() {
    let dir = tempfile::tempdir().unwrap();
    let hist = dir.path().join("h.csv");
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/bench-against");
    let o = std::process::Command::new(tool)
        .args(["HEAD~1", "--sizes", "100", "--threads", "1", "--rounds", "2", "--record", &s(&hist)])
        .args(["--layers", &s(&dir.path().join("layers"))])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("| paper-100 | step (World::run) | 1 |"), "{out}");
    let l = lines(&std::fs::read_to_string(&hist).unwrap());
    let runs: std::collections::BTreeSet<&str> = l.iter().map(|l| l["run"].as_str()).collect();
    assert_eq!(runs.len(), 2, "one run for each side");
    assert!(l.iter().all(|l| l["repeat"] == "2"), "two rounds of --repeat 1 each");
}
