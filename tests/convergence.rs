//! `granresp convergence`: the bottom response converges as `dt -> 0`, outputs parse, bad
//! arguments give one line naming the option.

mod common;

use common::granresp;

/// The stiffest mode of the default scene is the tangential-rotational one of two smallest
/// disks: `t_c = pi / sqrt(3 kt / m_eff)`, `m_eff = rho pi Rmin^2 / 2` (kt = 750, Rmin = 1/3).
fn contact_time() -> f64 {
    let m_eff = 0.5 * std::f64::consts::PI / 9.0;
    std::f64::consts::PI / (3.0 * 750.0 / m_eff).sqrt()
}

#[test]
fn bottom_response_converges_as_the_time_step_shrinks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    // No --layer: the built-in paper-100 layer (seed 1) is deposited.
    let o = granresp(&[
        "convergence",
        "--out",
        out.to_str().unwrap(),
        "--steps-per-contact",
        "50,12.5,100,25",
        "--tolerances",
        "1",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["convergence.csv", "convergence.json", "convergence.svg", "convergence.png", "layer.ckpt"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("convergence.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name} column"));
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    let (s, dt, err, steps) = (col("steps_per_contact"), col("dt"), col("error"), col("steps"));
    let t_c = contact_time();
    for r in &rows {
        assert!((r[dt] * r[s] / t_c - 1.0).abs() < 1e-5, "dt = t_c / s must hold: {r:?}");
    }
    let s_col: Vec<f64> = rows.iter().map(|r| r[s]).collect();
    assert_eq!(s_col, [12.5, 25.0, 50.0, 100.0], "cases in ascending s");
    let e: Vec<f64> = rows.iter().map(|r| r[err]).collect();
    assert_eq!(e[3], 0.0, "the finest run is the reference");
    // Towards the reference the error falls at every halving of dt, and by more than 2 over
    // a factor 4 (an error that did not depend on dt, e.g. a stopping-criterion floor, fails).
    assert!(e[0] > e[1] && e[1] > e[2] && e[2] > 0.0, "error must fall as dt shrinks: {e:?}");
    assert!(e[0] > 2.0 * e[2], "error must fall faster than dt^0.5: {e:?}");
    // A few per cent: the runs measure the same response.
    assert!(e[0] < 0.1, "coarsest run far from the reference: {e:?}");
    // The protocol is fixed in physical time: steps grow about like s.
    let ratio = rows[3][steps] / rows[0][steps];
    assert!(ratio > 4.0 && ratio < 16.0, "steps of s = 100 against s = 12.5: {ratio}");

    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("convergence.json")).unwrap()).unwrap();
    assert_eq!(j["reference_steps_per_contact"], 100.0);
    assert_eq!(j["points"].as_array().unwrap().len(), 3);
    for c in j["cases"].as_array().unwrap() {
        // Every case is a valid response: the bottom carries F0 (sum rule, overload.sum_rule_tol).
        assert!(c["max_sum_rule_residual"].as_f64().unwrap() < 0.01, "{c}");
    }
    let orders = j["orders"].as_array().unwrap();
    assert_eq!(orders.len(), 3, "one order per successive pair");
    // Against the reference the order is positive; the last pair ends on the reference (e = 0).
    assert!(orders[..2].iter().all(|o| o["against_reference"].as_f64().unwrap() > 0.0), "{orders:?}");
    assert!(orders[2]["against_reference"].is_null());
}

#[test]
fn bad_arguments_give_one_line_naming_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    let layer = dir.path().join("none.ckpt");
    let cases: [(&[&str], &str); 5] = [
        (&["--steps-per-contact", "0,50"], "--steps-per-contact"),
        (&["--steps-per-contact=-5,50"], "--steps-per-contact"),
        (&["--steps-per-contact", "50"], "--steps-per-contact"),
        (&["--tolerances", "1,nan"], "--tolerances"),
        (&["--points", "0"], "--points"),
    ];
    for (extra, option) in cases {
        let mut args = vec!["convergence", "--out", out.to_str().unwrap(), "--layer", layer.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = granresp(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: one line: {err}");
        assert!(err.contains(option) && !err.contains("panicked"), "{extra:?}: {err}");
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
