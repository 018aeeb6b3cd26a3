//! The stability matrix (`granresp stability`, `granresp::study::stability`): the quick grid
//! through the binary (every outcome class: static, a blow-up with its cause, a refusal
//! naming its key), and representative cells through the library.

mod common;

use common::granresp;
use granresp::scene::Scene;
use granresp::study::stability::{Cell, cell_scene, design, run_cell};

#[test]
fn the_quick_grid_writes_its_table_figure_and_summary_with_the_named_causes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("S");
    let o = granresp(&["stability", "--quick", "--quiet", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["stability.csv", "summary.json", "stability.svg", "stability.png"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("stability.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.splitn(16, ',').collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    let (deposit, response, cause) = (8, 12, 15);
    // The paper point and kn = 1e2: both stages static.
    for r in &rows[..2] {
        assert_eq!((r[deposit], r[response]), ("static", "static"), "{r:?}");
    }
    // F0 = 1000 weights: the response blows up, named by the overlap it reached.
    assert_eq!((rows[2][deposit], rows[2][response]), ("static", "blew up"), "{:?}", rows[2]);
    assert!(rows[2][cause].contains("overlap with grain") && rows[2][cause].contains("reached"), "{}", rows[2][cause]);
    // numerics.dt = 1: refused by validation, naming the key and the limit.
    assert_eq!(rows[3][deposit], "refused");
    assert!(rows[3][cause].contains("numerics.dt") && rows[3][cause].contains("stability limit"), "{}", rows[3][cause]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        (summary["stable"].as_u64(), summary["blew_up"].as_u64(), summary["refused"].as_u64()),
        (Some(2), Some(1), Some(1))
    );
}

fn paper_cell(f: impl FnOnce(&mut Cell)) -> Cell {
    let mut c = design(true)[0].clone();
    f(&mut c);
    c
}

#[test]
fn kn_1e7_stays_stable_because_the_time_step_scales_as_one_over_root_kn() {
    let preset = Scene::preset("paper-100").unwrap();
    let stiff = paper_cell(|c| c.kn = 1e7);
    let dt = |c: &Cell| cell_scene(&preset, c).validate().unwrap().dynamics.dt();
    // t_c = pi / sqrt(kn / m_eff - ...) of every mode scales as kn^(-1/2) (kt = 0.75 kn, the
    // damping ratio fixed): 1e4 times stiffer, 100 times shorter.
    let ratio = dt(&paper_cell(|_| {})) / dt(&stiff);
    assert!((ratio - 100.0).abs() < 1e-9 * 100.0, "dt ratio {ratio}");
    let r = run_cell(&preset, &stiff, 1);
    assert_eq!((r.deposit.status.as_str(), r.response.status.as_str()), ("static", "static"), "{r:?}");
    assert!(r.energy_rise < 1e-3, "the integrator made energy: {}", r.energy_rise);
}

#[test]
fn a_frictionless_cell_and_a_monodisperse_cell_are_run_not_refused() {
    let preset = Scene::preset("paper-100").unwrap();
    for cell in [paper_cell(|c| c.mu = 0.0), paper_cell(|c| c.r_ratio = 1.0)] {
        let r = run_cell(&preset, &cell, 1);
        assert_ne!(r.deposit.status, "refused", "{cell:?}: {r:?}");
        assert!(r.deposit.steps > 0, "{r:?}");
    }
}

/// The paper-400 matrix's two deposition limits (README, Stability matrix): the rain onto a
/// thicker layer hits harder, and `kn = 1e2` (static on paper-100) or `Rmax/Rmin = 10` on the
/// paper's `kn = 1e3` drive an overlap past the blow-up fraction of the smaller radius; the
/// run stops there, named, instead of depositing a layer of interpenetrated grains.
#[test]
fn the_paper_400_rain_blows_up_named_at_kn_1e2_and_at_a_radius_ratio_of_10() {
    let preset = Scene::preset("paper-400").unwrap();
    for cell in [paper_cell(|c| c.kn = 1e2), paper_cell(|c| c.r_ratio = 10.0)] {
        let r = run_cell(&preset, &cell, 1);
        assert_eq!((r.deposit.status.as_str(), r.response.status.as_str()), ("blew up", "skipped"), "{r:?}");
        let cause = &r.deposit.cause;
        assert!(cause.contains("overlap with grain") && cause.contains("of the smaller radius"), "{cause}");
        let reached: f64 = cause.split("reached ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        assert!(reached > 0.5, "a blow-up below the 0.5 limit: {cause}");
    }
}
