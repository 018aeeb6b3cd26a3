//! `granresp bench`: a quick run on a tiny layer (paper-100, deposited into a temporary
//! layer directory) prints a markdown table of positive numbers and writes the same rows as
//! JSON; bad options give a one-line error and a non-zero exit.

mod common;

use common::granresp;
use granresp::bench::harness::ROUND_TRIP_FIGURE as ROUND_TRIP;

/// The table rows `| layer | grains | measurement | threads | median | min | max | unit | notes |`.
fn table_rows(stdout: &str) -> Vec<Vec<String>> {
    stdout
        .lines()
        .filter(|l| l.starts_with("| paper-"))
        .map(|l| l.trim().trim_matches('|').split('|').map(|c| c.trim().to_string()).collect())
        .collect()
}

/// The samples of the row of `layer`, `measurement` and `threads` in a `--json` report.
fn samples(j: &serde_json::Value, layer: &str, measurement: &str, threads: u64) -> Vec<f64> {
    let rows = j["rows"].as_array().unwrap();
    let row = rows.iter().find(|r| r["layer"] == layer && r["measurement"] == measurement && r["threads"] == threads);
    let row = row.unwrap_or_else(|| panic!("no {measurement} of {layer} on {threads}"));
    row["samples"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
}

/// `ratios` are `over / under` round by round, for the three rounds of `--quick`.
fn assert_round_ratios(ratios: &[f64], over: &[f64], under: &[f64]) {
    assert_eq!(ratios.len(), 3);
    for ((s, b), a) in ratios.iter().zip(over).zip(under) {
        assert!((s - b / a).abs() <= 1e-12 * s, "round ratio {s} against {b} / {a}");
    }
}

#[test]
fn quick_bench_on_a_tiny_layer_prints_a_table_of_positive_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let layers = dir.path().join("layers");
    let json = dir.path().join("bench.json");
    let args = ["bench", "--quick", "--sizes", "100", "--threads", "1,2", "--layers"];
    let mut args: Vec<&str> = args.to_vec();
    args.extend([layers.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    let o = granresp(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(layers.join("paper-100.ckpt").is_file(), "the missing layer is deposited and cached");
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.starts_with("## "), "{out}");
    assert!(out.contains("| layer | grains | measurement | threads | median | min | max | unit | notes |"), "{out}");
    let rows = table_rows(&out);
    for want in [
        "step (World::run)",
        "step speed-up, 2 over 1 thread",
        ROUND_TRIP,
        "neighbour rebuild",
        "Morton sort + rebuild",
        "stiffness assembly",
        "Cholesky factorization",
        "solve, all surface grains",
        "world state (grains + neighbour list + pair states + step scratch)",
    ] {
        assert!(rows.iter().any(|r| r[2] == want), "no row {want:?} in\n{out}");
    }
    // Two step rows (1 and 2 threads) and one row per rebuild kind and thread count.
    assert_eq!(rows.iter().filter(|r| r[2] == "step (World::run)").count(), 2, "{out}");
    assert_eq!(rows.iter().filter(|r| r[2] == "neighbour rebuild").count(), 2, "{out}");
    for r in &rows {
        assert_eq!(r.len(), 9, "{r:?}");
        assert_eq!(r[0], "paper-100");
        assert!(r[1].parse::<usize>().unwrap() > 100, "grains include the fixed bottom: {r:?}");
        let v: Vec<f64> = r[4..7].iter().map(|c| c.parse().unwrap_or_else(|_| panic!("{r:?}"))).collect();
        assert!(v.iter().all(|&x| x > 0.0 && x.is_finite()), "{r:?}");
        assert!(v[1] <= v[0] && v[0] <= v[2], "min <= median <= max: {r:?}");
    }
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(j["rows"].as_array().unwrap().len(), rows.len());
    assert_eq!(j["repeat"], 3);
    for key in ["date", "commit", "cpu", "target_features", "command"] {
        assert!(j.get(key).is_some(), "bench.json lacks {key}");
    }
    assert_eq!(j["rows"][0]["samples"].as_array().unwrap().len(), 3);
    // The speed-up is taken within each round: its samples are the rounds' ratios.
    let (one, two) =
        (samples(&j, "paper-100", "step (World::run)", 1), samples(&j, "paper-100", "step (World::run)", 2));
    assert_round_ratios(&samples(&j, "paper-100", "step speed-up, 2 over 1 thread", 2), &two, &one);
    // The cores' round trip is measured before each two-thread run, and only there.
    let trips = samples(&j, "paper-100", ROUND_TRIP, 2);
    assert_eq!(trips.len(), 3, "one per round: {trips:?}");
    assert!(trips.iter().all(|&ns| ns.is_finite() && ns > 0.0), "{trips:?}");
    let rows = j["rows"].as_array().unwrap();
    assert!(!rows.iter().any(|r| r["measurement"] == ROUND_TRIP && r["threads"] == 1));
}

/// With two sizes, the second one's step rate is also given over the first one's, taken
/// within each round.
#[test]
fn a_second_size_is_compared_with_the_first_within_each_round() {
    let dir = tempfile::tempdir().unwrap();
    let (layers, json) = (dir.path().join("layers"), dir.path().join("bench.json"));
    let args = ["bench", "--quick", "--sizes", "100,400", "--threads", "1", "--layers", layers.to_str().unwrap()];
    let o = granresp(&[&args[..], &["--json", json.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (small, large) =
        (samples(&j, "paper-100", "step (World::run)", 1), samples(&j, "paper-400", "step (World::run)", 1));
    assert_round_ratios(&samples(&j, "paper-400", "step rate over paper-100's", 1), &large, &small);
    let rows = j["rows"].as_array().unwrap();
    assert!(!rows.iter().any(|r| r["layer"] == "paper-100" && r["measurement"] == "step rate over paper-100's"));
    assert!(!rows.iter().any(|r| r["measurement"] == ROUND_TRIP), "one thread only");
}

#[test]
fn bad_bench_options_give_one_line_and_fail() {
    for (args, needle) in [
        (&["bench", "--threads", "0"][..], "--threads"),
        (&["bench", "--sizes", "123"][..], "paper-123"),
        (&["bench", "--repeat", "0"][..], "--repeat"),
    ] {
        let o = granresp(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.trim_end().lines().count(), 1, "error is not one line: {e}");
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(o.stdout.is_empty(), "{args:?} printed a table");
    }
}
