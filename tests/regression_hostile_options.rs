//! Regression: command-line values that used to be misread, double counted, checked only
//! after the work, or run for minutes: `--f0 -1` (read as an unknown flag), duplicate
//! `--depths` / `--points` (a point counted twice understates the standard error), a sweep
//! whose seeds overflow, `bench --json DIR` (refused only after all its measurements), and a
//! huge `--f0` (which spent minutes binning grains thrown kilometres up). Each is refused with
//! exit status 2 and one line naming the option, before `--out` is created, or ends quickly.

mod common;

use common::granresp;

use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

/// A deposited paper-100 layer in `dir/L`.
fn layer(dir: &Path) -> String {
    let l = dir.join("L");
    let out = granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", l.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    l.join("layer.ckpt").display().to_string()
}

/// Checks a refusal: status 2, one line naming `named`, and `out` not created.
fn refused(out: &Output, named: &str, out_dir: &Path) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{named}: {:?} {err}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "{named}: not one line: {err}");
    assert!(err.contains(named), "the message must name {named}: {err}");
    assert!(!out_dir.exists(), "{named}: --out was created by a refused run");
}

#[test]
fn respond_refuses_negative_and_duplicate_values_before_creating_out() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = layer(dir.path());
    let r = dir.path().join("R");
    let rs = r.to_str().unwrap();
    refused(&granresp(&["respond", "--layer", &ckpt, "--out", rs, "--f0", "-1"]), "--f0", &r);
    refused(&granresp(&["respond", "--layer", &ckpt, "--out", rs, "--depths", "0.5,0.5"]), "--depths", &r);
    refused(&granresp(&["respond", "--layer", &ckpt, "--out", rs, "--depths", "0.5,1.5"]), "--depths", &r);
    refused(&granresp(&["respond", "--layer", &ckpt, "--out", rs, "--points", "5,5"]), "--points", &r);
    refused(&granresp(&["respond", "--layer", &ckpt, "--out", rs, "--window-over-z", "-0.77"]), "--window-over-z", &r);
}

#[test]
fn a_huge_overload_blows_up_quickly_with_a_diagnosis() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = layer(dir.path());
    for f0 in ["1e6", "1e10"] {
        let r = dir.path().join(format!("R{f0}"));
        let start = Instant::now();
        let out = granresp(&["respond", "--layer", &ckpt, "--out", r.to_str().unwrap(), "--f0", f0, "--no-figures"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--f0 {f0}: {err}");
        assert!(err.contains("blew up at step"), "--f0 {f0}: {err}");
        assert!(start.elapsed() < Duration::from_secs(30), "--f0 {f0} took {:?}", start.elapsed());
    }
}

#[test]
fn a_sweep_whose_seeds_overflow_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sweep.toml");
    std::fs::write(&file, "version = 1\nsizes = [100]\nrealizations = [2]\nfirst_seed = 18446744073709551615\n")
        .unwrap();
    let out_dir = dir.path().join("S");
    let out = granresp(&["sweep", "--sweep", file.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    refused(&out, "first_seed", &out_dir);
}

#[test]
fn bench_json_into_a_folder_is_refused_before_measuring() {
    let dir = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let out = granresp(&["bench", "--quick", "--sizes", "100", "--json", dir.path().to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--json"), "{err}");
    assert!(out.stdout.is_empty(), "nothing is measured before the refusal");
    assert!(start.elapsed() < Duration::from_secs(2), "refused after {:?}", start.elapsed());
}
