//! Regression: scene values that used to crash, abort, run without end or fail only after a
//! run (overflowing grid sizes, a width of 1e300, a check interval longer than the step
//! budget, an infinite kinetic energy, no gravity, a blow-up check switched off, impossible
//! radii or damping, a width narrower than the grid, a zero overload) are refused before any
//! work: exit status 2, one line on stderr naming the key, nothing created in `--out`, in
//! well under a second each.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The paper-100 scene printed by the binary, with `section.key = value` replaced.
fn scene_with(dir: &Path, section: &str, key: &str, value: &str) -> std::path::PathBuf {
    let out = Command::new(env!("CARGO_BIN_EXE_granresp")).args(["scene", "--preset", "paper-100"]).output().unwrap();
    let mut current = String::new();
    let mut replaced = false;
    let text: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|line| {
            if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                current = name.to_string();
            }
            let is_key = line.split('=').next().map(|k| k.trim() == key).unwrap_or(false);
            if current == section && is_key {
                replaced = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect();
    assert!(replaced, "{section}.{key} not in the printed scene");
    let path = dir.join(format!("{section}.{key}.toml"));
    std::fs::write(&path, text.join("\n") + "\n").unwrap();
    path
}

/// Runs `deposit --scene` on the scene and checks the refusal.
fn refused(section: &str, key: &str, value: &str, named: &str) {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_with(dir.path(), section, key, value);
    let out_dir = dir.path().join("out");
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_granresp"))
        .args(["deposit", "--quiet", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("{section}.{key} = {value}: still running after 20 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{section}.{key} = {value}: status {:?}, stderr {err}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "{section}.{key} = {value}: not one line: {err}");
    assert!(err.contains(&format!("{named}: ")), "{section}.{key} = {value}: the message must name {named}: {err}");
    assert!(err.len() < 400, "{section}.{key} = {value}: message too long: {err}");
    assert!(!out_dir.exists(), "{section}.{key} = {value}: --out was created by a refused run");
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{section}.{key} = {value}: the refusal took {:?}",
        start.elapsed()
    );
}

#[test]
fn grid_sizes_that_overflow_or_exhaust_memory_are_refused() {
    refused("layer", "n_rows", "9223372036854775807", "layer.n_rows");
    refused("layer", "n_rows", "1e5", "layer.n_rows");
    refused("layer", "n_cols", "1000000000", "layer.width");
    refused("layer", "width", "1e300", "layer.width");
}

#[test]
fn runs_that_could_never_end_are_refused() {
    refused("equilibrium", "check_interval", "30000000", "equilibrium.check_interval");
    refused("equilibrium", "max_steps", "1", "equilibrium.check_interval");
    refused("layer", "v0", "1e300", "layer.v0");
    refused("gravity", "g", "0.0", "gravity.g");
    refused("numerics", "max_overlap_fraction", "9.2e18", "numerics.max_overlap_fraction");
}

#[test]
fn values_blamed_on_other_keys_or_found_only_by_running_are_refused_by_name() {
    refused("grains", "r_min", "1e-300", "grains.r_min");
    refused("contact", "zeta", "9.2e18", "contact.zeta");
    refused("layer", "width", "10.0", "layer.width");
    refused("overload", "f0", "0.0", "overload.f0");
    refused("numerics", "skin", "5.0", "numerics.skin");
    refused("contact", "mu", "1e9", "contact.mu");
}
