//! LAMMPS data in and out (`granresp export --lammps`, `granresp import --lammps-data`): a
//! pure-Rust round trip, refusals, and (where Debian's `lmp` is installed; `.ci/run` installs
//! it, and under CI its absence fails) a round trip through LAMMPS itself whose energies agree.

mod common;

use common::granresp;
use granresp::io::lammps::{data_string, parse_data};
use granresp::protocol::Layer;
use granresp::study::lammps::{ImportRequest, imported_layer};
use granresp::with_world;
use std::path::{Path, PathBuf};
use std::process::Command;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(out: &std::process::Output, what: &str) -> String {
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{what} failed: {text}{}", String::from_utf8_lossy(&out.stderr));
    text
}

fn deposit(dir: &Path) -> PathBuf {
    let out = dir.join("layer");
    ok(&granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", s(&out)]), "deposit");
    out
}

fn import_req(data: &Path, scene: &Path) -> ImportRequest {
    ImportRequest { data: data.into(), scene: Some(scene.into()), fixed_types: vec![2] }
}

/// Kinetic (translation + rotation) and potential energy `sum m g y` of a layer's mobile grains.
fn energies(l: &Layer) -> (f64, f64) {
    with_world!(&l.world, w => (w.kinetic_energy(), w.potential_energy()))
}

#[test]
fn export_then_import_gives_the_same_grains_and_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let layer_dir = deposit(tmp.path());
    let layer = granresp::io::checkpoint::load(&layer_dir.join("layer.ckpt")).unwrap();
    let records = with_world!(&layer.world, w => w.grains().records_by_tag());
    // The file format alone: every field back bit for bit.
    let text = data_string(&records, layer.scene.width(), 1.0, "t");
    assert_eq!(parse_data(&text, "t").unwrap().records(&[2]), records);

    let d = tmp.path().join("export");
    ok(&granresp(&["export", "--lammps", s(&layer_dir.join("layer.ckpt")), "--out", s(&d)]), "export");
    let back = imported_layer(&import_req(&d.join("data.lmp"), &d.join("scene.toml"))).unwrap();
    assert_eq!(with_world!(&back.world, w => w.grains().records_by_tag()), records);
    let mut scene = layer.scene.clone();
    scene.layer.width = scene.width();
    assert_eq!(back.scene, scene, "the same scene, its width explicit");
    assert_eq!(with_world!(&back.world, w => w.dt()), with_world!(&layer.world, w => w.dt()));
    // And `granresp run` of the exported scene.toml + grains.csv starts from the same grains.
    assert_eq!(std::fs::read(d.join("grains.csv")).unwrap(), std::fs::read(layer_dir.join("grains.csv")).unwrap());
}

#[test]
fn bad_imports_and_exports_are_one_line_and_create_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let layer_dir = deposit(tmp.path());
    let d = tmp.path().join("export");
    ok(&granresp(&["export", "--lammps", s(&layer_dir.join("layer.ckpt")), "--out", s(&d)]), "export");
    let data = d.join("data.lmp");
    let out = tmp.path().join("never");
    let refuse = |args: &[&str], want: &str| {
        let o = granresp(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want) && err.trim().lines().count() == 1, "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} created --out");
    };
    refuse(
        &["import", "--lammps-data", s(&data), "--fixed-types", "3", "--out", s(&out)],
        "no atom of the fixed types 3 (--fixed-types)",
    );
    refuse(
        &["import", "--lammps-data", s(&data), "--fixed-types", "1,2", "--out", s(&out)],
        "every atom is of a fixed type 1,2",
    );
    // Radii outside the scene's range: the default scene is the paper's, [1/3, 2/3].
    let big = std::fs::read_to_string(&data).unwrap().replacen(" 2 0.", " 2 1.9", 1);
    let big_path = tmp.path().join("big.lmp");
    std::fs::write(&big_path, big).unwrap();
    refuse(&["import", "--lammps-data", s(&big_path), "--out", s(&out)], "is outside [grains.r_min, grains.r_max]");
    let triclinic = std::fs::read_to_string(&data).unwrap().replacen("zlo zhi", "zlo zhi\n0 0 0 xy xz yz", 1);
    std::fs::write(&big_path, triclinic).unwrap();
    refuse(&["import", "--lammps-data", s(&big_path), "--out", s(&out)], "a triclinic box");
    let wide = std::fs::read_to_string(d.join("scene.toml")).unwrap().replacen("width = 26.", "width = 27.", 1);
    let wide_path = tmp.path().join("wide.toml");
    std::fs::write(&wide_path, wide).unwrap();
    refuse(&["import", "--lammps-data", s(&data), "--scene", s(&wide_path), "--out", s(&out)], "layer.width = 27.");
    refuse(
        &["export", "--lammps", s(&layer_dir.join("layer.ckpt")), "--pair", "granular", "--out", s(&out)],
        "--pair granular: contact.zeta = 1 is above 0.636",
    );
}

/// `lmp` where installed; None (with the reason printed) outside CI.
fn lmp() -> Option<()> {
    if Command::new("lmp").arg("-h").output().is_ok_and(|o| o.status.success()) {
        return Some(());
    }
    let why = "no `lmp` on PATH (Debian: apt-get install -y lammps; .ci/run installs it)";
    assert!(std::env::var_os("CI").is_none(), "{why}: CI must run the LAMMPS round trip");
    eprintln!("SKIPPED the LAMMPS round trip: {why}");
    None
}

/// Runs `in.granresp` in `dir` for `steps` steps with thermo every `every`; the thermo rows
/// `step -> (kinetic translation + rotation, potential)`.
fn run_lammps(dir: &Path, steps: u64, every: u64) -> Vec<(u64, f64, f64)> {
    let (steps, every) = (steps.to_string(), every.to_string());
    let out = Command::new("lmp")
        .args(["-in", "in.granresp", "-var", "steps", &steps, "-var", "thermo_every", &every])
        .args(["-log", "log.lammps", "-screen", "none", "-nocite"])
        .current_dir(dir)
        .output()
        .expect("lmp runs");
    ok(&out, "lmp");
    let log = std::fs::read_to_string(dir.join("log.lammps")).unwrap();
    let rows: Vec<(u64, f64, f64)> = log
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("Step c_ke c_erot c_pe"))
        .skip(1)
        .map_while(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let n = |k: usize| f.get(k)?.parse::<f64>().ok();
            Some((f.first()?.parse().ok()?, n(1)? + n(2)?, n(3)?))
        })
        .collect();
    assert!(!rows.is_empty(), "no thermo rows in {}", dir.join("log.lammps").display());
    rows
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn lammps_runs_the_export_and_its_result_imports_with_the_same_energies() {
    if lmp().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let layer_dir = deposit(tmp.path());
    let layer = granresp::io::checkpoint::load(&layer_dir.join("layer.ckpt")).unwrap();

    // 1. The default export (gran/hooke/history): LAMMPS's own energies of the start and of
    // its state after 500 steps equal those granresp computes for the imported files (same
    // masses rho pi r^2, disk inertia, velocities, spins, heights), to the round-off of
    // 17-digit output and summation order.
    let d = tmp.path().join("export");
    ok(&granresp(&["export", "--lammps", s(&layer_dir.join("layer.ckpt")), "--out", s(&d)]), "export");
    let rows = run_lammps(&d, 500, 100);
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    assert_eq!((first.0, last.0), (0, 500));
    let start = imported_layer(&import_req(&d.join("data.lmp"), &d.join("scene.toml"))).unwrap();
    let after = imported_layer(&import_req(&d.join("final.lmp"), &d.join("scene.toml"))).unwrap();
    let ((k0, p0), (k1, p1)) = (energies(&start), energies(&after));
    assert!(rel(k0, first.1) < 1e-12 && rel(p0, first.2) < 1e-12, "start: {k0} {p0} vs LAMMPS {first:?}");
    assert!(rel(k1, last.1) < 1e-12 && rel(p1, last.2) < 1e-12, "after 500: {k1} {p1} vs LAMMPS {last:?}");
    assert!(k1 > 1e3 * k0, "the layer moved in LAMMPS (its tangential springs start at zero)");
    // Bit for bit, grain by grain (the energy sums themselves run in storage order, which
    // the import does not keep, and so may differ in the last digit).
    let heights = |l: &Layer| with_world!(&l.world, w => w.grains().records_by_tag().iter().map(|r| (r.tag, r.y)).collect::<Vec<_>>());
    assert_eq!(heights(&start), heights(&layer), "the export starts from the layer's own heights");
    assert!(rel(p0, energies(&layer).1) < 1e-14, "potential energy {p0} vs the layer's {}", energies(&layer).1);

    // The imported result relaxes to the deposition criteria and responds.
    let l2 = tmp.path().join("imported");
    let text = ok(
        &granresp(&[
            "import",
            "--lammps-data",
            s(&d.join("final.lmp")),
            "--scene",
            s(&d.join("scene.toml")),
            "--quiet",
            "--out",
            s(&l2),
        ]),
        "import",
    );
    assert!(text.contains("criteria (all hold)"), "{text}");
    let relaxed = granresp::io::checkpoint::load(&l2.join("layer.ckpt")).unwrap();
    let (tags, r): (Vec<_>, Vec<_>) =
        with_world!(&relaxed.world, w => w.grains().records_by_tag()).iter().map(|g| ((g.tag, g.fixed), g.r)).unzip();
    let orig = with_world!(&layer.world, w => w.grains().records_by_tag());
    assert_eq!(tags, orig.iter().map(|g| (g.tag, g.fixed)).collect::<Vec<_>>());
    assert_eq!(r, orig.iter().map(|g| g.r).collect::<Vec<_>>());
    // Without its springs the layer settles until they carry the friction again: each contact
    // slides by at most mu f_n,max / kt, so a grain sinks by at most (layers) x that, and the
    // potential energy falls by at most N m_max g (h/<D> + 1) mu f_n,max / kt.
    let scene = &layer.scene;
    let fn_max = with_world!(&layer.world, w => w.contacts().iter().map(|c| c.force.f_n).fold(0.0, f64::max));
    let layers =
        with_world!(&layer.world, w => w.grains().y.iter().cloned().fold(0.0, f64::max)) / scene.mean_diameter() + 1.0;
    let m_max = scene.grains.density * std::f64::consts::PI * scene.grains.r_max.powi(2);
    let bound =
        scene.n_mobile() as f64 * m_max * scene.gravity.g * layers * scene.contact.mu * fn_max / scene.contact.kt;
    let drop = energies(&layer).1 - energies(&relaxed).1;
    println!(
        "potential energy: deposited {}, LAMMPS 500 steps + import {}: drop {drop:.4e}, bound {bound:.4e}",
        energies(&layer).1,
        energies(&relaxed).1
    );
    assert!(drop > 0.0 && drop < bound, "drop {drop}, bound {bound}");
    let r2 = tmp.path().join("respond");
    ok(
        &granresp(&[
            "respond",
            "--layer",
            s(&l2.join("layer.ckpt")),
            "--points",
            "90",
            "--no-figures",
            "--quiet",
            "--out",
            s(&r2),
        ]),
        "respond of the imported layer",
    );

    // 2. The same start with granresp's per-pair damping reproduced exactly (pair granular,
    // damping tsuji; possible for zeta <= 0.636, so zeta = 0.5 here): the 500-step histories of
    // the kinetic energy and of the potential energy released agree with `granresp run` to 1%
    // of their largest values. Measured: 0.11% and 0.14%. What remains different is below that
    // (LAMMPS's dashpot sees the half-step velocity, an O(dt/t_c) difference in the dissipation;
    // granular's torque arm is r - delta/2); what this must catch moves them far more (measured:
    // sphere inertia 2/5 instead of 1/2: 4.1% and 2.6%; the damping halved: 16% and 5.5%).
    let s05 = std::fs::read_to_string(d.join("scene.toml")).unwrap().replacen("zeta = 1.0", "zeta = 0.5", 1);
    assert!(s05.contains("zeta = 0.5"));
    let s05_path = tmp.path().join("zeta05.toml");
    std::fs::write(&s05_path, s05).unwrap();
    let d5 = tmp.path().join("granular");
    let grains = layer_dir.join("grains.csv");
    ok(
        &granresp(&["export", "--scene", s(&s05_path), "--grains", s(&grains), "--pair", "granular", "--out", s(&d5)]),
        "export",
    );
    let lam = run_lammps(&d5, 500, 50);
    let g5 = tmp.path().join("granresp-run");
    ok(
        &granresp(&[
            "run",
            "--scene",
            s(&d5.join("scene.toml")),
            "--grains",
            s(&d5.join("grains.csv")),
            "--steps",
            "500",
            "--energy-every",
            "50",
            "--out",
            s(&g5),
        ]),
        "run",
    );
    let ours: Vec<(u64, f64, f64)> = std::fs::read_to_string(g5.join("energy.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (f[0] as u64, f[2], f[4])
        })
        .collect();
    assert_eq!(ours.iter().map(|r| r.0).collect::<Vec<_>>(), lam.iter().map(|r| r.0).collect::<Vec<_>>());
    let ke_peak = ours.iter().map(|r| r.1).fold(0.0, f64::max);
    let released = |rows: &[(u64, f64, f64)], k: usize| rows[0].2 - rows[k].2;
    let pe_peak = (0..ours.len()).map(|k| released(&ours, k).abs()).fold(0.0, f64::max);
    let ke_dev = ours.iter().zip(&lam).map(|(a, b)| (a.1 - b.1).abs()).fold(0.0, f64::max) / ke_peak;
    let pe_dev = (0..ours.len()).map(|k| (released(&ours, k) - released(&lam, k)).abs()).fold(0.0, f64::max) / pe_peak;
    println!(
        "granresp run vs LAMMPS granular, 500 steps: max |dKE| / peak KE = {ke_dev:.2e}, max |d released PE| / peak = {pe_dev:.2e}"
    );
    assert!(ke_dev < 0.01 && pe_dev < 0.01, "KE {ke_dev}, PE {pe_dev}");
}
