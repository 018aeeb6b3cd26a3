//! Regression: grain tables that `run` used to accept in silence, ending with NaN or wrong
//! physics (two grains at the same place, radii of 1e-300 or 1e6 or smaller than the scene's
//! `r_min` with the scene's time step, centres outside the periodic box, initial overlaps of
//! 0.9 radii) are refused before any step with one line naming the grain, or handled (a
//! centre far outside the box is wrapped into it).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const HEADER: &str = "id,x,y,r,vx,vy,omega,fixed\n";

/// A default scene (paper radii 1/3 to 2/3) of width 10 without gravity.
fn scene(dir: &Path) -> PathBuf {
    let p = dir.join("scene.toml");
    std::fs::write(&p, "version = 1\n[layer]\nwidth = 10.0\n[gravity]\ng = 0.0\n").unwrap();
    p
}

fn run(dir: &Path, table: &str) -> (Output, PathBuf) {
    let grains = dir.join("grains.csv");
    std::fs::write(&grains, format!("{HEADER}{table}")).unwrap();
    let out = dir.join("R");
    let o = Command::new(env!("CARGO_BIN_EXE_granresp"))
        .args(["run", "--steps", "200", "--scene"])
        .arg(scene(dir))
        .arg("--grains")
        .arg(&grains)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (o, out)
}

fn refused(table: &str, named: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (out, out_dir) = run(dir.path(), table);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{table}: {:?} {err}", out.status);
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(named), "the message must name {named}: {err}");
    assert!(!out_dir.exists(), "--out was created by a refused run");
}

#[test]
fn radii_outside_the_scene_range_are_refused_naming_the_grain() {
    refused("0,2.0,2.0,1e-300,0,0,0,0\n1,5.0,2.0,0.5,0,0,0,0\n", "grain 0: radius");
    refused("0,2.0,2.0,0.5,0,0,0,0\n1,5.0,2.0,1e6,0,0,0,0\n", "grain 1: radius");
    // Smaller than r_min: the scene's time step would be too long for it (it rebounded with
    // a restitution coefficient of 1.27).
    refused("0,2.0,2.0,0.1,0.5,0,0,0\n1,2.3,2.0,0.1,-0.5,0,0,0\n", "grain 0: radius");
}

#[test]
fn coincident_or_deeply_overlapping_grains_are_refused() {
    refused("0,2.0,2.0,0.5,0,0,0,0\n1,2.0,2.0,0.5,0,0,0,0\n", "grains 0 and 1 overlap");
    refused("0,2.0,2.0,0.5,0,0,0,0\n1,2.55,2.0,0.5,0,0,0,0\n", "numerics.max_overlap_fraction");
}

#[test]
fn a_centre_outside_the_periodic_box_is_wrapped_into_it() {
    let dir = tempfile::tempdir().unwrap();
    let (out, out_dir) = run(dir.path(), "0,1e300,2.0,0.5,0,0,0,0\n1,-3.0,5.0,0.5,0,0,0,0\n");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(out_dir.join("final.csv")).unwrap();
    for line in text.lines().skip(1) {
        let x: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert!((0.0..10.0).contains(&x), "x = {x} outside [0, W)");
    }
}
