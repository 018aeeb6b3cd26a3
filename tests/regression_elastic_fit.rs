//! `elastic --fit` reads the `ensemble.csv` that `respond` really writes, coarse-grained rows
//! (`cg_sigma_*`) included, and fits its bottom profile.

mod common;

use common::granresp;

#[test]
fn elastic_fits_the_ensemble_of_a_real_respond_run() {
    let dir = tempfile::tempdir().unwrap();
    let (l, r, e) = (dir.path().join("L"), dir.path().join("R"), dir.path().join("E"));
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "3", "--out", l.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ckpt = l.join("layer.ckpt");
    let o = granresp(&[
        "respond",
        "--layer",
        ckpt.to_str().unwrap(),
        "--out",
        r.to_str().unwrap(),
        "--no-figures",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ensemble = r.join("ensemble.csv");
    let text = std::fs::read_to_string(&ensemble).unwrap();
    assert!(text.lines().any(|l| l.starts_with("cg_sigma_zz,")), "respond writes the coarse-grained rows");
    let o = granresp(&["elastic", "--fit", ensemble.to_str().unwrap(), "--out", e.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("fit of ") && out.contains("nu = "), "{out}");
    let fit: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(e.join("fit.json")).unwrap()).unwrap();
    assert_eq!(fit["component"], "sigma_zz");
    assert!(fit["fit"]["n_points"].as_u64().unwrap() >= 5, "{fit}");
    for f in ["elastic.csv", "elastic.svg", "elastic.png", "fit.svg", "fit.png"] {
        assert!(e.join(f).exists(), "{f} missing");
    }
}
