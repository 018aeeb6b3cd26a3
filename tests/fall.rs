//! The capped fall of a rain (`preparation.max_fall_speed`, `granresp::protocol::fall`).
//!
//! Analytic result (derived here, not taken from the code): a grain falling from rest under
//! `g` with its speed capped at `v` reaches `v` at `t = v/g`, having fallen `v^2/(2g)`, and
//! then falls at `v`: after a time `T > v/g` it is `v^2/(2g) + v (T - v/g)` lower. The stage
//! caps every `CAP_EVERY` steps, so between two caps the grain speeds up by at most
//! `CAP_EVERY g dt` beyond `v`: it falls at least as far as the continuous cap and at most
//! `CAP_EVERY g dt T` farther; velocity Verlet is exact for a constant force, so nothing
//! else moves it.
//!
//! The rain it is for: a 60-row grid (the depth of N = 14,400) rained freely at the paper's
//! `kn` blows up under the impacts (the overlap passes the blow-up fraction within the first
//! 20,000 steps); capped at 7 `sqrt(g <D>)`, about the impact speed of the top rows of the
//! paper-6400 rain, the same grid lands and keeps settling.
mod common;

use common::{assert_refused, fixed, granresp, mobile, world};
use granresp::engine::Frictionless;
use granresp::protocol::fall::{CAP_EVERY, capped_fall};
use granresp::scene::Scene;

#[test]
fn a_lone_grain_falls_at_the_capped_speed_after_accelerating_to_it() {
    let mut scene = Scene::default();
    scene.contact.mu = 0.0;
    (scene.layer.n_rows, scene.layer.n_cols, scene.layer.width) = (1, 4, 50.0);
    let (y0, r, v, g) = (100.0, 0.5, 2.0, scene.gravity.g);
    // The bottom grain is half a period away: the falling grain meets nothing.
    let recs = [mobile(0, 0.0, y0, r, 0.0, 0.0, 0.0), fixed(1, 25.0, 0.0, r)];
    let mut w = world::<Frictionless>(&scene, &recs);
    let fall = capped_fall(&mut w, v, g);
    let t = fall.steps as f64 * w.dt();
    assert!(t > v / g, "the stage ({t}) must outlast the acceleration ({})", v / g);
    let continuous = y0 - (v * v / (2.0 * g) + v * (t - v / g));
    let overshoot = CAP_EVERY as f64 * g * w.dt() * t;
    let y = w.grains().y[common::row(&w, 0)];
    assert!(y <= continuous + 1e-9, "fell less than at the cap: y = {y}, continuous {continuous}");
    assert!(y >= continuous - overshoot, "fell {} beyond the cap, more than {overshoot}", continuous - y);
    // The stage ends with a cap: the grain leaves it at exactly v, straight down.
    let k = common::row(&w, 0);
    assert!((w.grains().vy[k] + v).abs() < 1e-12 && w.grains().vx[k] == 0.0, "vy = {}", w.grains().vy[k]);
    assert!(fall.capped > 0);
}

/// A 60 x 16 grid at the paper's parameters, free or capped.
fn tall_grid_scene(dir: &std::path::Path, cap: f64) -> String {
    let mut scene = Scene::preset("paper-6400").unwrap();
    (scene.layer.n_rows, scene.layer.n_cols) = (60, 16);
    scene.preparation.max_fall_speed = cap;
    let path = dir.join(format!("tall-{cap}.toml"));
    std::fs::write(&path, toml::to_string(&scene).unwrap()).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn a_tall_grid_blows_up_in_free_fall_and_lands_with_the_cap() {
    let dir = tempfile::tempdir().unwrap();
    let free = tall_grid_scene(dir.path(), 0.0);
    let out = dir.path().join("free");
    let run = granresp(&["deposit", "--scene", &free, "--seed", "1", "--out", out.to_str().unwrap(), "--quiet"]);
    assert_refused(&run, &["blew up at step", "overlap", "max_overlap_fraction"]);
    let blew_at: u64 = String::from_utf8_lossy(&run.stderr)
        .split("blew up at step ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(blew_at < 20_000, "free fall blew up at step {blew_at}");
    // Capped: 80,000 steps (four times the free blow-up, past the end of the capped stage)
    // end without a blow-up, only without equilibrium yet.
    let capped = tall_grid_scene(dir.path(), 7.0);
    let out = dir.path().join("capped");
    let run = granresp(&[
        "deposit",
        "--scene",
        &capped,
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--max-steps",
        "80000",
    ]);
    assert_refused(&run, &["no equilibrium after 80000 steps"]);
    assert!(out.join("partial.ckpt").is_file());
}

#[test]
fn a_fall_speed_cap_is_refused_where_it_cannot_apply() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, f64, &[&str]); 5] = [
        ("paper-100", -1.0, &["preparation.max_fall_speed", "-1"]),
        ("paper-100", f64::NAN, &["preparation.max_fall_speed", "NaN"]),
        ("crystal-100", 5.0, &["preparation.max_fall_speed", "crystal"]),
        ("paper-100-compressed", 5.0, &["preparation.max_fall_speed", "compressed"]),
        ("paper-100-oblique", 0.5, &["preparation.max_fall_speed", "vx_over_sqrt_gd"]),
    ];
    for (k, &(preset, cap, named)) in cases.iter().enumerate() {
        let mut scene = Scene::preset(preset).unwrap();
        scene.preparation.max_fall_speed = cap;
        let text = toml::to_string(&scene).unwrap();
        let path = dir.path().join(format!("case-{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.path().join(format!("out-{k}"));
        let run = granresp(&["deposit", "--scene", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_refused(&run, named);
        assert!(!out.join("layer.ckpt").exists());
    }
}
