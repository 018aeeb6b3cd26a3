//! `granresp convergence`: the reference is finer than every case in `dt` and the ramp and at
//! the tightest static tolerance, an order is
//! reported only between errors well above the reference's own error, the axes are the time
//! step, the ramp and the static solve's tolerance, the order of a problem of known order
//! comes out right, and bad arguments give one line naming the option.

mod common;

use common::{disk_mass, granresp};
use granresp::engine::{Frictionless, World};
use granresp::response::convergence::{ORDER_MARGIN, observed_order};
use granresp::scene::Scene;
use serde_json::Value;
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::Path;

/// The stiffest mode of the default scene is the tangential-rotational one of two smallest
/// disks: `t_c = pi / sqrt(3 kt / m_eff)`, `m_eff = rho pi Rmin^2 / 2` (kt = 750, Rmin = 1/3).
fn contact_time() -> f64 {
    let m_eff = 0.5 * PI / 9.0;
    PI / (3.0 * 750.0 / m_eff).sqrt()
}

/// `convergence.csv` as (header, rows of fields).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    (head, lines.map(|l| l.split(',').map(String::from).collect()).collect())
}

/// Runs the study on the default paper-100 layer (seed 1) with a tiny grid.
fn small_study(out: &Path) {
    let o = granresp(&[
        "convergence",
        "--out",
        out.to_str().unwrap(),
        "--steps-per-contact",
        "25",
        "--ramp",
        "5000",
        "--static-tol",
        "10000",
        "--points",
        "2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_reference_is_finer_than_every_case_and_orders_need_errors_above_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    small_study(&out);
    for f in [
        "convergence.csv",
        "summary.json",
        "convergence_peak.svg",
        "convergence_peak.png",
        "convergence_fwhm.svg",
        "convergence_fwhm.png",
        "layer-1.ckpt",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let (head, rows) = read_csv(&out.join("convergence.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name} column"));
    let num = |r: &Vec<String>, name: &str| -> f64 { r[col(name)].parse().unwrap() };
    let j: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();

    // The axes are exactly dt, ramp and static_tol, each with the default (12.5, the response
    // runs' t_c/dt, overload.time_step_factor = 4 times the layer's t_c/50; 10000; 1) and the
    // value asked for, coarse to fine.
    let axes: BTreeSet<&str> = rows.iter().map(|r| r[col("axis")].as_str()).collect();
    assert_eq!(axes, BTreeSet::from(["dt", "ramp", "static_tol"]));
    let series =
        |axis: &str| -> Vec<f64> { rows.iter().filter(|r| r[col("axis")] == axis).map(|r| num(r, "value")).collect() };
    assert_eq!(series("dt"), [12.5, 25.0]);
    assert_eq!(series("ramp"), [5000.0, 10000.0]);
    assert_eq!(series("static_tol"), [10000.0, 1.0]);
    let t_c = contact_time();
    for r in &rows {
        let s = num(r, "steps_per_contact");
        assert!((num(r, "dt") * s / t_c - 1.0).abs() < 1e-5, "dt = t_c / s must hold: {r:?}");
        // The ramp lasts the same physical time at every dt: value (steps at t_c/50) x s / 50.
        let ramp_at_50 = if r[col("axis")] == "ramp" { num(r, "value") } else { 10000.0 };
        assert_eq!(num(r, "ramp_steps"), (ramp_at_50 * s / 50.0).round(), "{r:?}");
        // Every run is a valid response: the bottom carries F0 (overload.sum_rule_tol).
        assert!(num(r, "max_sum_rule_residual") < 0.01, "{r:?}");
    }

    // The reference is finer than every case in dt and ramp, at the tightest static tolerance.
    let reference = &j["reference_numerics"];
    let cases = j["cases"].as_array().unwrap();
    assert_eq!(cases.len(), rows.len());
    for c in cases {
        let n = &c["numerics"];
        assert!(reference["steps_per_contact"].as_f64() > n["steps_per_contact"].as_f64(), "{c}");
        assert!(reference["ramp_steps"].as_u64() > n["ramp_steps"].as_u64(), "{c}");
        assert!(reference["static_tol_factor"].as_f64() <= n["static_tol_factor"].as_f64(), "{c}");
    }
    assert_eq!(reference["steps_per_contact"], 50.0);
    assert_eq!(reference["ramp_steps"], 20000);
    assert_eq!(reference["static_tol_factor"], 1.0);
    assert_eq!(j["reference"]["static_refusals"], 0, "the reference's static solves are all accepted");

    // No order where either error is not above ORDER_MARGIN x the reference's own error, none
    // for the first case of an axis; the reference's error estimate and the statistical
    // errors are there.
    let own = &j["reference_error"];
    let stat = &j["statistical_error"];
    for q in ["peak", "fwhm"] {
        assert!(own[q].as_f64().unwrap() >= 0.0 && stat[q].as_f64().unwrap() > 0.0, "{own} {stat}");
    }
    for (i, r) in rows.iter().enumerate() {
        for q in ["peak", "fwhm", "profile"] {
            let order = &r[col(&format!("{q}_order"))];
            let floor = ORDER_MARGIN * own[q].as_f64().unwrap();
            let first = i == 0 || rows[i - 1][col("axis")] != r[col("axis")];
            let above =
                !first && num(r, &format!("{q}_error")) > floor && num(&rows[i - 1], &format!("{q}_error")) > floor;
            assert_eq!(!order.is_empty(), above, "row {i} {q}: order '{order}', floor {floor}: {r:?}");
        }
    }
    // The protocol is fixed in physical time: twice the steps at half the dt.
    let steps = |axis: &str, v: f64| rows.iter().find(|r| r[col("axis")] == axis && num(r, "value") == v).unwrap();
    let ratio = num(steps("dt", 25.0), "steps") / num(steps("dt", 12.5), "steps");
    assert!(ratio > 1.5 && ratio < 2.5, "steps of t_c/25 over t_c/12.5: {ratio}");
}

/// One grain of radius 1/2 resting on a fixed one of the same size, undamped and
/// frictionless, released at rest at half the static overlap `d* = m g / kn`: the gap
/// `u = y1 - y0 - 2r` is harmonic, `u(t) = -d* + (d*/2) cos(w t)`, `w = sqrt(kn / m)`, and
/// stays in contact. Velocity Verlet is second order in `dt` (its global phase error is
/// `w^3 dt^2 t / 24`), so the observed order between two coarse steps against the exact
/// solution (whose own error is zero) is 2. The gap is read at `w t = 4.5 pi`, where it
/// crosses its mean and a phase error shows linearly (at a turning point it would show as
/// its square, order 4).
#[test]
fn the_order_of_a_smooth_problem_is_that_of_velocity_verlet() {
    const R: f64 = 0.5;
    let mut s = Scene::default();
    s.contact.zeta = 0.0;
    s.contact.mu = 0.0;
    s.layer.width = 50.0;
    s.grains.r_min = R;
    s.grains.r_max = R;
    let m = disk_mass(s.grains.density, R);
    let (kn, g) = (s.contact.kn, s.gravity.g);
    let w = (kn / m).sqrt();
    let d_static = m * g / kn;
    let periods = 2.25;
    let error = |steps_per_period: u32| {
        s.numerics.dt = 2.0 * PI / w / steps_per_period as f64;
        let recs =
            [common::fixed(0, 20.0, 5.0, R), common::mobile(1, 20.0, 5.0 + 2.0 * R - 0.5 * d_static, R, 0.0, 0.0, 0.0)];
        let mut world: World<Frictionless> = common::world(&s, &recs);
        for _ in 0..(periods * steps_per_period as f64).round() as u32 {
            world.step();
        }
        let (a, b) = (common::row(&world, 0), common::row(&world, 1));
        let u = world.grains().y[b] - world.grains().y[a] - 2.0 * R;
        let exact = -d_static + 0.5 * d_static * (2.0 * PI * periods).cos();
        (u - exact).abs() / (0.5 * d_static)
    };
    let e: Vec<f64> = [40, 80, 160].into_iter().map(error).collect();
    println!("errors at 40, 80, 160 steps per period: {e:?}");
    for k in 0..2 {
        let p = observed_order(e[k], e[k + 1], 2.0, 0.0).expect("errors above an exact reference's");
        assert!((1.8..=2.2).contains(&p), "order {p} between {} and {} steps per period", 40 << k, 80 << k);
    }
    // Against a reference whose own error is the finer case's, or within ORDER_MARGIN of it,
    // no order is reported; one ORDER_MARGIN-fold better, it is.
    assert_eq!(observed_order(e[0], e[1], 2.0, e[1]), None);
    assert_eq!(observed_order(e[0], e[1], 2.0, e[1] / ORDER_MARGIN), None);
    assert!(observed_order(e[0], e[1], 2.0, 0.9 * e[1] / ORDER_MARGIN).is_some());
}

/// The study's own quantity on a paper-400 set (3 layers x 3 points, the default grid, a few
/// minutes on 2 threads): the command of the README's and PERF.md's error budget. The
/// reference must resolve the question it is asked: its own error below the set's
/// statistical error, for the peak and the FWHM.
#[test]
#[ignore = "a few minutes: the paper-400 error budget (README, PERF.md)"]
fn paper_400_error_budget() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    let o = granresp(&[
        "convergence",
        "--preset",
        "paper-400",
        "--seeds",
        "1,2,3",
        "--points",
        "3",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!("{}", String::from_utf8_lossy(&o.stdout));
    let j: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for q in ["peak", "fwhm"] {
        let own = j["reference_error"][q].as_f64().unwrap();
        let stat = j["statistical_error"][q].as_f64().unwrap();
        assert!(own < stat, "{q}: the reference's own error {own} is not below the statistical error {stat}");
    }
}

#[test]
fn bad_arguments_give_one_line_naming_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    let layer = dir.path().join("none.ckpt");
    let cases: [(&[&str], &str); 6] = [
        (&["--steps-per-contact", "0,50"], "--steps-per-contact"),
        (&["--steps-per-contact=-5,50"], "--steps-per-contact"),
        (&["--static-tol", "1,nan"], "--static-tol"),
        (&["--ramp", "0"], "--ramp"),
        (&["--points", "0"], "--points"),
        (&["--preset", "paper-100"], "--layer"),
    ];
    for (extra, option) in cases {
        let mut args = vec!["convergence", "--out", out.to_str().unwrap(), "--layer", layer.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = granresp(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: one line: {err}");
        assert!(err.contains(option) && !err.contains("panicked"), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?}: --out was created by a refused run");
    }
    // A time step above the stability limit names the option and the limit.
    let dep = dir.path().join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "2", "--out", dep.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success());
    let ckpt = dep.join("layer.ckpt");
    let o = granresp(&[
        "convergence",
        "--out",
        out.to_str().unwrap(),
        "--layer",
        ckpt.to_str().unwrap(),
        "--steps-per-contact",
        "1,50",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--steps-per-contact") && err.contains("stability limit"), "{err}");
    assert!(!out.join("convergence.csv").exists(), "nothing is written for a refused run");
}
