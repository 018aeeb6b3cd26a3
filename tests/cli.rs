//! The command-line contract (SPEC section 9): verbs, outputs, one-line errors, exit codes.

mod common;

use common::granresp;

use std::path::Path;
use std::process::Output;

fn stderr_line(o: &Output) -> String {
    let s = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(s.trim_end().lines().count(), 1, "error is not one line: {s}");
    s
}

#[test]
fn scene_prints_a_preset_that_reads_back() {
    let o = granresp(&["scene", "--preset", "paper-100"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("n_rows = 5"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, &text).unwrap();
    let out = dir.path().join("L");
    let o = granresp(&["deposit", "--scene", path.to_str().unwrap(), "--seed", "2", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["layer.ckpt", "summary.json", "grains.csv", "contacts.csv"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["steps", "dt", "wall_s", "particle_steps_per_s", "seed", "n_grains", "h_over_mean_d", "width"] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    let c = &summary["criteria"];
    for key in
        ["contacts_changed", "sliding_contacts", "bottom_force_rel_error", "min_contacts", "kinetic_energy_per_grain"]
    {
        assert!(c.get(key).is_some(), "criteria lack {key}");
    }
    assert_eq!(c["all_hold"], serde_json::Value::Bool(true));
    assert_eq!(summary["n_grains"], 100);
    assert_eq!(summary["seed"], 2);
    let header = std::fs::read_to_string(out.join("contacts.csv")).unwrap();
    assert!(header.starts_with("i,j,xc,yc,nx,ny,fn,ft,sliding\n"));
    let grains = std::fs::read_to_string(out.join("grains.csv")).unwrap();
    assert!(grains.starts_with("id,x,y,r,vx,vy,omega,fixed\n"));
}

#[test]
fn bad_scene_gives_one_line_naming_the_key_and_keeps_old_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "old").unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, "version = 1\n[contact]\nkn = -5.0\n").unwrap();
    let o = granresp(&["deposit", "--scene", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr_line(&o);
    assert!(e.contains("contact.kn") && e.contains("bad.toml"), "{e}");
    assert_eq!(std::fs::read_to_string(out.join("summary.json")).unwrap(), "old");
    let o = granresp(&["scene", "--preset", "paper-7"]);
    assert!(!o.status.success());
    assert!(stderr_line(&o).contains("paper-7"));
    let o = granresp(&["deposit", "--resume", "/nonexistent.ckpt", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr_line(&o).contains("/nonexistent.ckpt"));
}

#[test]
fn run_of_a_two_grain_table_writes_final_energy_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, "version = 1\n[gravity]\ng = 0.0\n[contact]\nmu = 0.0\nzeta = 0.0\n[layer]\nwidth = 20.0\n")
        .unwrap();
    let grains = dir.path().join("g.csv");
    std::fs::write(&grains, "id,x,y,r,vx,vy,omega,fixed\n0,5.0,1.0,0.5,1.0,0.0,0.0,0\n1,7.0,1.0,0.5,-1.0,0.0,0.0,0\n")
        .unwrap();
    let out = dir.path().join("R");
    let o = granresp(&[
        "run",
        "--scene",
        scene.to_str().unwrap(),
        "--grains",
        grains.to_str().unwrap(),
        "--steps",
        "4000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let energy = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let mut lines = energy.lines();
    assert_eq!(lines.next(), Some("step,time,kinetic,elastic,potential"));
    // Undamped, frictionless, no gravity: the collision returns all kinetic energy, 2 * 1/2 m v^2.
    let m = std::f64::consts::PI * 0.25;
    let last: Vec<f64> = energy.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert!((last[2] - m).abs() < 1e-3 * m, "kinetic energy after the collision {} vs {m}", last[2]);
    let fin = std::fs::read_to_string(out.join("final.csv")).unwrap();
    let rows: Vec<Vec<f64>> = fin.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert!(rows[0][4] < -0.99 && rows[1][4] > 0.99, "the grains must have bounced: {fin}");
    assert!(Path::new(&out.join("summary.json")).exists());
}

#[test]
fn respond_linear_writes_every_component_line_probe_and_coarse_grained() {
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("L");
    let r = dir.path().join("R");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "3", "--out", l.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ckpt = l.join("layer.ckpt");
    let o = granresp(&[
        "respond",
        "--layer",
        ckpt.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
        "--method",
        "linear",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ens = std::fs::read_to_string(r.join("ensemble.csv")).unwrap();
    for c in ["sigma_zz", "sigma_xz", "sigma_xx", "cg_sigma_zz", "cg_sigma_xz", "cg_sigma_xx"] {
        assert!(ens.lines().any(|l| l.starts_with(&format!("{c},"))), "{c} missing");
        assert!(r.join(format!("response_{c}.png")).exists() && r.join(format!("response_{c}.svg")).exists());
    }
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(r.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["method"], "linear");
    assert_eq!(s["sum_rule_ok"], true);
    assert!(s["max_sum_rule_residual"].as_f64().unwrap() < 1e-9);
}

/// `respond` ends each MD point with a static solve by default and reports it per point;
/// `--md-to-rest` relaxes by MD alone (and says so), with the same sum rule.
#[test]
fn respond_reports_the_static_solve_and_md_to_rest_turns_it_off() {
    let dir = tempfile::tempdir().unwrap();
    let l = dir.path().join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "3", "--out", l.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ckpt = l.join("layer.ckpt");
    let mut solved = Vec::new();
    for (name, extra) in [("fast", None), ("md", Some("--md-to-rest"))] {
        let r = dir.path().join(name);
        let mut args = vec!["respond", "--layer", ckpt.to_str().unwrap(), "--out", r.to_str().unwrap()];
        args.extend(["--points", "80", "--no-figures", "--quiet"]);
        args.extend(extra);
        let o = granresp(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(text.contains("relaxation: MD"), "{text}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(r.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["sum_rule_ok"], true);
        let p = &s["points"][0];
        solved.push((p["static_solve"].is_object(), p["steps"].as_u64().unwrap(), text));
    }
    assert!(solved[0].0 && solved[0].2.contains("static solve after 10 quiet tests: 1 of 1"), "{}", solved[0].2);
    assert!(!solved[1].0 && solved[1].2.contains("MD to rest (--md-to-rest)"), "{}", solved[1].2);
    assert!(solved[0].1 < solved[1].1, "steps {} vs {}", solved[0].1, solved[1].1);
}

/// `elastic --theta` turns the orthotropic axes (the profile's peak moves towards the tilt);
/// bad angles and misplaced `--theta` / `--fit-theta` are refused with one line, exit 2, and
/// no output folder.
#[test]
fn elastic_theta_is_a_rotation_and_bad_angles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("E");
    let o_s = out.to_str().unwrap();
    let ortho = ["elastic", "--medium", "orthotropic", "--c11", "1", "--c33", "2", "--c13", "0.3", "--c55", "0.4"];
    let with = |extra: &[&str]| -> Vec<String> {
        ortho.iter().chain(extra).chain(&["--out", o_s]).map(|s| s.to_string()).collect()
    };
    let run = |args: &[String]| granresp(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let o = run(&with(&["--theta", "20"]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("axes at theta = 20.00 deg") && text.contains("peak 0.8435 at x = 0.142 h"), "{text}");
    std::fs::remove_dir_all(&out).unwrap();
    for (extra, want) in [
        (vec!["--theta", "nan"], "--theta: elastic medium: theta = NaN deg"),
        (vec!["--theta", "1e300"], "must be finite, in [-180, 180]"),
        (vec!["--fit-theta"], "--fit-theta: only with --fit"),
        (vec!["--theta", "10", "--fit", "x.csv"], "--theta: not with --fit"),
    ] {
        let o = run(&with(&extra));
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(stderr_line(&o).contains(want), "{extra:?}: {}", stderr_line(&o));
        assert!(!out.exists(), "{extra:?} created --out");
    }
    let o = granresp(&["elastic", "--theta", "10", "--out", o_s]);
    assert!(o.status.code() == Some(2) && stderr_line(&o).contains("--theta: only with --medium orthotropic"));
    let o = granresp(&["elastic", "--fit-theta", "--fit", "x.csv", "--out", o_s]);
    assert!(o.status.code() == Some(2) && stderr_line(&o).contains("--fit-theta: only with --medium orthotropic"));
}
