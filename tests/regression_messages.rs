//! Regression: the messages of the real binary (issue 14, item 5). A missing input printed its
//! OS cause twice; a run out of steps printed the criteria as a Rust debug struct; `elastic
//! --fit`, `convergence --layer` and `validate` created `--out` before refusing an input or an
//! option; `compare --points` with a tag beyond the layer panicked; blow-ups did not name the
//! grain. Each message is checked on stderr: one line, exit status 2, each cause once.

mod common;

use common::granresp;
use std::path::Path;
use std::process::Output;

/// stderr of a refused run: exit status 2 and exactly one line.
fn one_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{:?}: {err}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    err
}

/// A deposited paper-100 layer in `dir/L`.
fn layer(dir: &Path) -> String {
    let l = dir.join("L");
    let out = granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", l.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    l.join("layer.ckpt").display().to_string()
}

#[test]
fn a_missing_input_names_its_os_cause_once_and_creates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope").join("layer.ckpt");
    let m = missing.to_str().unwrap();
    let o = dir.path().join("O");
    let os = o.to_str().unwrap();
    let runs: [&[&str]; 7] = [
        &["respond", "--layer", m, "--out", os],
        &["validate", "--layer", m, "--out", os],
        &["compare", "--layer", m, "--out", os],
        &["convergence", "--layer", m, "--out", os],
        &["elastic", "--fit", m, "--out", os],
        &["sweep", "--sweep", m, "--out", os],
        &["deposit", "--resume", m, "--out", os],
    ];
    for args in runs {
        let err = one_line(&granresp(args));
        assert!(err.contains(m), "{args:?}: the message must name the file: {err}");
        let cause = "No such file or directory";
        assert_eq!(err.matches(cause).count(), 1, "{args:?}: the OS cause must be said once: {err}");
        assert!(!o.exists(), "{args:?}: --out was created by a refused run");
    }
}

#[test]
fn options_are_checked_before_out_is_created() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = layer(dir.path());
    let o = dir.path().join("O");
    let os = o.to_str().unwrap();
    let bad_table = dir.path().join("L").join("grains.csv");
    let bt = bad_table.to_str().unwrap();
    let runs: [(&[&str], &str); 8] = [
        (&["elastic", "--fit", bt, "--out", os], "expected the header"),
        (&["validate", "--layer", &ckpt, "--out", os, "--linearity-threshold", "-1"], "--linearity-threshold"),
        (&["validate", "--layer", &ckpt, "--out", os, "--window-over-z", "-0.77"], "--window-over-z"),
        (&["validate", "--layer", &ckpt, "--out", os, "--points", "3,300"], "--points"),
        (&["compare", "--layer", &ckpt, "--out", os, "--points", "3,300"], "--points"),
        (&["compare", "--layer", &ckpt, "--out", os, "--points", "3,3"], "--points"),
        (&["respond", "--layer", &ckpt, "--out", os, "--checkpoint-every", "-1"], "--checkpoint-every"),
        (&["convergence", "--layer", &ckpt, "--out", os, "--static-tol", "-1"], "--static-tol"),
    ];
    for (args, named) in runs {
        let err = one_line(&granresp(args));
        assert!(err.contains(named), "{args:?}: the message must name {named}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!o.exists(), "{args:?}: --out was created by a refused run");
    }
}

/// `--max-steps` ends the deposition with the criteria in the progress line's words
/// (`changed N | sliding N | bottom err X | min contacts N | KE X`), not a debug struct.
#[test]
fn a_run_out_of_steps_prints_the_criteria_as_the_progress_line_does() {
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("L");
    let out = granresp(&[
        "deposit",
        "--preset",
        "paper-100",
        "--seed",
        "1",
        "--quiet",
        "--max-steps",
        "1000",
        "--out",
        l.to_str().unwrap(),
    ]);
    let err = one_line(&out);
    assert!(!err.contains('{') && !err.contains("Criteria"), "a debug struct: {err}");
    let words = err.split("last criteria: ").nth(1).unwrap_or_else(|| panic!("no criteria: {err}"));
    let fields: Vec<&str> = words.split(';').next().unwrap().split(" | ").collect();
    let names: Vec<String> = fields.iter().map(|f| f.rsplit_once(' ').expect("name value").0.to_string()).collect();
    assert_eq!(names, ["changed", "sliding", "bottom err", "min contacts", "KE"], "{err}");
    // 1000 steps into the rain nothing is static yet: grains still fall (KE > 0).
    let ke: f64 = fields[4].rsplit_once(' ').unwrap().1.parse().expect("KE is a number");
    assert!(ke > 1e-8, "{err}");
}

/// A layer too soft for its weight (kn = 10) blows up on an overlap with the bottom: the
/// message names the step, the mobile grain, its position and the bottom grain it overlaps.
#[test]
fn a_blow_up_names_the_grain_its_position_and_the_step() {
    let dir = tempfile::tempdir().unwrap();
    let scene = String::from_utf8(granresp(&["scene", "--preset", "paper-100"]).stdout).unwrap();
    let soft: String = scene
        .lines()
        .map(|l| match l.split_whitespace().next() {
            Some("kn") => "kn = 10.0".to_string(),
            Some("kt") => "kt = 7.5".to_string(),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = dir.path().join("soft.toml");
    std::fs::write(&file, soft).unwrap();
    let l = dir.path().join("L");
    let out = granresp(&[
        "deposit",
        "--scene",
        file.to_str().unwrap(),
        "--seed",
        "1",
        "--quiet",
        "--out",
        l.to_str().unwrap(),
    ]);
    let err = one_line(&out);
    // blew up at step S, grain T at (x = X, y = Y): its overlap with grain B reached ...
    let num = |after: &str, until: char| -> f64 {
        let rest = err.split(after).nth(1).unwrap_or_else(|| panic!("no '{after}': {err}"));
        rest[..rest.find(until).unwrap()].trim().parse().unwrap_or_else(|_| panic!("'{after}': {err}"))
    };
    let step = num("blew up at step ", ',');
    let grain = num(", grain ", ' ');
    let y = num("y = ", ')');
    let partner = num("overlap with grain ", ' ');
    assert!(step > 0.0 && step % 100.0 == 0.0, "the step of a test: {err}");
    // paper-100: tags 0..100 are the mobile grains, the bottom line comes after.
    assert!(grain < 100.0 && partner >= 100.0, "a mobile grain on a bottom grain: {err}");
    // Touching a bottom grain (centre at y = 0) means a centre below r_i + r_j <= 4/3.
    assert!((0.0..4.0 / 3.0).contains(&y), "{err}");
    assert!(err.contains("likely cause"), "{err}");
}

/// A huge overload shoots the loaded grain through the layer: the blow-up names it.
#[test]
fn an_overload_blow_up_names_the_loaded_grain() {
    let dir = tempfile::tempdir().unwrap();
    let ckpt = layer(dir.path());
    let r = dir.path().join("R");
    let out = granresp(&[
        "respond",
        "--layer",
        &ckpt,
        "--points",
        "70",
        "--f0",
        "1e6",
        "--no-figures",
        "--out",
        r.to_str().unwrap(),
    ]);
    let err = one_line(&out);
    assert!(err.contains("blew up at step ") && err.contains(", grain 70 at (x = "), "{err}");
}
