//! Preparation histories: every `[preparation]` kind deposits a small layer that ends static
//! with the five criteria met; the crystal has the triangular packing's analytic area
//! fraction; the oblique rain tilts the contact fabric in the sign of its horizontal
//! velocity; a sheared layer's fabric tilts towards the compressive axis of its shear and
//! keeps most of the strain; the default rain keeps its bytes.

mod common;

use granresp::engine::Grains;
use granresp::io::checkpoint;
use granresp::protocol::compress::compress;
use granresp::protocol::shear::shear;
use granresp::protocol::{Layer, Tolerances};
use granresp::scene::{PreparationKind, Scene};
use granresp::stress::fabric::{FabricPair, fabric};
use granresp::with_world;
use sha2::{Digest, Sha256};
use std::f64::consts::PI;

/// Area of the disk `(y0, r)` below height `t`: `r^2 (asin(s/r) + pi/2) + s sqrt(r^2 - s^2)`, `s = t - y0` clamped to `[-r, r]`.
fn disk_area_below(y0: f64, r: f64, t: f64) -> f64 {
    let s = (t - y0).clamp(-r, r);
    r * r * ((s / r).asin() + PI / 2.0) + s * (r * r - s * s).sqrt()
}

/// Area fraction of the mobile grains in the horizontal strip `[lo, hi]` of a periodic width `w`.
fn strip_area_fraction(g: &Grains, w: f64, lo: f64, hi: f64) -> f64 {
    let covered: f64 = (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .map(|k| disk_area_below(g.y[k], g.r[k], hi) - disk_area_below(g.y[k], g.r[k], lo))
        .sum();
    covered / (w * (hi - lo))
}

/// Deposits `scene` (seed `seed`) and returns the layer, checked by [`check_static`].
fn deposited(scene: &Scene, seed: u64) -> Layer {
    let mut layer = Layer::prepare(scene, seed).unwrap();
    let out = layer.deposit(&mut |_| {}).unwrap();
    check_static(&layer, &out, scene);
    layer
}

/// Checks that a deposition ended with all five criteria and that the bottom carries the
/// weight (recomputed from the state).
fn check_static(layer: &Layer, out: &granresp::protocol::Outcome, scene: &Scene) {
    assert!(out.criteria.all_hold, "{:?}", out.criteria);
    assert_eq!(out.criteria.sliding_contacts, 0);
    assert!(out.criteria.min_contacts >= 2);
    let (n_mobile, bottom, weight) = with_world!(&layer.world, w => {
        let g = w.grains();
        ((0..g.len()).filter(|&k| !g.is_fixed(k)).count(), w.bottom_force(), w.mobile_weight())
    });
    assert_eq!(n_mobile, scene.n_mobile());
    assert!((bottom - weight).abs() <= 1e-4 * weight, "bottom {bottom} weight {weight}");
}

fn layer_fabric(layer: &Layer) -> FabricPair {
    with_world!(&layer.world, w => fabric(&w.contacts())).unwrap()
}

#[test]
fn every_preparation_deposits_a_static_layer() {
    for name in [
        "paper-100-oblique",
        "crystal-100",
        "crystal-100-frictionless",
        "crystal-100-disordered",
        "crystal-100-disordered-frictionless",
    ] {
        let scene = Scene::preset(name).unwrap();
        let layer = deposited(&scene, 1);
        let f = layer_fabric(&layer);
        assert!(f.contacts.contacts >= scene.n_mobile(), "{name}: {f:?}");
    }
    // The disordered crystal leaves round(0.02 * 100) = 2 sites empty.
    assert_eq!(Scene::preset("crystal-100-disordered").unwrap().n_mobile(), 98);
}

#[test]
fn the_crystal_has_the_triangular_area_fraction() {
    let scene = Scene::preset("crystal-400").unwrap();
    assert_eq!(scene.preparation.kind, PreparationKind::Crystal);
    let analytic = PI / (2.0 * 3f64.sqrt());
    let rh = 3f64.sqrt() / 2.0 * 2.0 * scene.grains.r_max;
    // The bulk: from the centre line of mobile row 2 to that of row 7 (5 row periods), away
    // from the bottom line and the free top.
    let (lo, hi) = (3.0 * rh, 8.0 * rh);
    let prepared = Layer::prepare(&scene, 1).unwrap();
    let before = with_world!(&prepared.world, w => strip_area_fraction(w.grains(), w.width(), lo, hi));
    assert!((before - analytic).abs() < 1e-12, "{before} vs {analytic}");
    // After the deposition gravity has squeezed the rows together (overlaps ~ weight above / kn):
    // the same grains' strip, moved down with them, is denser by less than 1%.
    let layer = deposited(&scene, 1);
    let (after, drop) = with_world!(&layer.world, w => {
        let g = w.grains();
        let row = |k: usize| (0..g.len()).filter(move |&i| !g.is_fixed(i) && ((g.y[i] / rh).round() as usize) == k);
        let mean_y = |k: usize| row(k).map(|i| g.y[i]).sum::<f64>() / row(k).count() as f64;
        let (lo2, hi2) = (mean_y(3), mean_y(8));
        (strip_area_fraction(g, w.width(), lo2, hi2), (hi - lo) - (hi2 - lo2))
    });
    assert!(drop > 0.0, "gravity compresses the crystal: {drop}");
    assert!(after > analytic && after < analytic * 1.01, "{after} vs {analytic}");
    // Horizontal neighbours stay exactly 2 R apart (the periodic rows have no horizontal
    // strain) and carry no force; each grain rests on the two below: 2 contacts per grain at
    // +-60 degrees from z (F_zz = 3/4) carry the weight. A few horizontal pairs touch by
    // round-off (overlap ~1e-16) and are counted, without force.
    let f = layer_fabric(&layer);
    assert!(f.contacts.contacts >= 2 * scene.n_mobile() && f.contacts.contacts <= 2 * scene.n_mobile() + 40, "{f:?}");
    let fw = &f.force_weighted;
    assert!((fw.f_zz - 0.75).abs() < 2e-3 && fw.f_xz.abs() < 1e-9, "{f:?}");
}

#[test]
fn oblique_rain_tilts_the_fabric_in_the_sign_of_its_velocity() {
    let mut angles = Vec::new();
    for vx in [2.0, -2.0] {
        let mut scene = Scene::preset("paper-400-oblique").unwrap();
        scene.preparation.vx_over_sqrt_gd = vx;
        let f = layer_fabric(&deposited(&scene, 1));
        angles.push(f.contacts.angle_deg);
        assert!(f.contacts.f_xz * vx > 0.0, "vx {vx}: {f:?}");
        assert!(f.contacts.angle_deg * vx > 0.0, "vx {vx}: {f:?}");
    }
    eprintln!("fabric angles at vx = +-2 sqrt(g<D>): {angles:?}");
}

/// Simple shear `x += gamma y` (y up, the bottom fixed) stretches the diagonal `(1, 1)` and
/// shortens `(1, -1)`: for `gamma > 0` the compressive axis points down and towards `+x`, at
/// +45 degrees from the depth axis `z` (down) towards `+x`, where `n_x n_z = +1/2`. Contacts
/// gather along the compressive axis, so `F_xz` takes the sign of `gamma` and the major
/// axis lies between gravity's (0) and the compressive axis (45 degrees); all from the
/// geometry, not from the code.
#[test]
fn a_sheared_layer_tilts_its_fabric_towards_the_compressive_axis() {
    for gamma in [0.3, -0.3] {
        let mut scene = Scene::preset("paper-100-sheared").unwrap();
        scene.preparation.shear_strain = gamma;
        let mut layer = Layer::prepare(&scene, 1).unwrap();
        layer.settle(&Tolerances::deposition(&scene), &mut |_| {}).unwrap();
        let before = with_world!(&layer.world, w => w.grains().records_by_tag());
        let s = &scene;
        let record = with_world!(&mut layer.world, w =>
            shear(w, gamma, s.layer.n_cols, s.mean_diameter(), s.grains.density));
        // The plate's displacement is the strain asked for, to a step's motion.
        assert!((record.displacement - gamma * record.height).abs() < 1e-3, "{record:?}");
        let f = record.under_shear.unwrap();
        for (what, fab) in [("contacts", f.contacts), ("force-weighted", f.force_weighted)] {
            assert!(fab.f_xz * gamma > 0.0, "gamma {gamma}, {what}: {fab:?}");
            let tilt = fab.angle_deg * gamma.signum();
            assert!(tilt > 5.0 && tilt < 60.0, "gamma {gamma}, {what}: {fab:?}");
        }
        // Relaxed to the criteria with the top freed: a static layer that keeps most of the
        // strain (least-squares slope of the grains' displacement against their height).
        let out = layer.deposit(&mut |_| {}).unwrap();
        assert!(out.criteria.all_hold && out.criteria.sliding_contacts == 0, "{:?}", out.criteria);
        let after = with_world!(&layer.world, w => w.grains().records_by_tag());
        let width = scene.width();
        let (mut sxy, mut syy) = (0.0, 0.0);
        for (a, b) in before.iter().zip(&after).filter(|(a, _)| !a.fixed) {
            let dx = b.x - a.x;
            sxy += (dx - width * (dx / width).round()) * a.y;
            syy += a.y * a.y;
        }
        let kept = sxy / syy / gamma;
        assert!(kept > 0.5 && kept <= 1.0, "gamma {gamma}: kept a fraction {kept} of the strain");
        eprintln!("gamma {gamma}: fabric under shear {f:?}; strain kept {kept:.3}; relaxed {:?}", layer_fabric(&layer));
    }
}

#[test]
fn the_default_rain_keeps_its_bytes() {
    // sha256 of the layer.ckpt of `granresp deposit --preset paper-100 --seed 3` written by
    // main at a2d8d3b, before `[preparation]` existed, before the deposition ended with the
    // static solve and settled at a coarser step: the old protocol (MD to rest at dt) with the
    // old scene values keeps it.
    let mut scene = Scene::preset("paper-100").unwrap();
    scene.equilibrium.static_solve_quiet_tests = 0;
    scene.equilibrium.static_solve_kinetic_energy = 1e-8;
    scene.equilibrium.settle_time_step_factor = 1.0;
    let mut layer = Layer::prepare(&scene, 3).unwrap();
    layer.deposit(&mut |_| {}).unwrap();
    let hash: String = Sha256::digest(checkpoint::to_bytes(&layer)).iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(hash, "abc2deaef2317a15e6828222981d1dff4b1f18208034ec8b8b94cbc90a7e0994");
    // Its scene names no settling factor; read back, it is the factor of its protocol (1),
    // not today's default (4).
    let back = checkpoint::from_bytes(&checkpoint::to_bytes(&layer), "old").unwrap();
    assert_eq!(back.scene.equilibrium.settle_time_step_factor, 1.0);
    assert_eq!(back.scene, scene);
    // A rain scene serializes without the section; the scene file reads it back either way.
    let text = toml::to_string(&Scene::preset("paper-400").unwrap()).unwrap();
    assert!(!text.contains("preparation"));
    let oblique = Scene::preset("paper-400-oblique").unwrap();
    assert_eq!(Scene::from_toml(&oblique.to_commented_toml("o")).unwrap().scene, oblique);
}

#[test]
fn preparation_keys_are_refused_out_of_range_or_out_of_place() {
    let refusal = |edit: &dyn Fn(&mut Scene)| {
        let mut s = Scene::preset("crystal-100").unwrap();
        edit(&mut s);
        s.validate().unwrap_err().to_string()
    };
    assert!(
        refusal(&|s| s.preparation.vacancies = 0.3).starts_with("preparation.vacancies: must be a number in [0, 0.25]")
    );
    assert!(refusal(&|s| s.preparation.vacancies = f64::NAN).starts_with("preparation.vacancies:"));
    assert!(
        refusal(&|s| s.preparation.vx_over_sqrt_gd = 1.0)
            .contains("applies only to preparation.kind = \"oblique-rain\"")
    );
    assert!(
        refusal(&|s| s.layer.width = 100.0).starts_with("layer.width: 100 differs from the crystal's lattice width")
    );
    assert!(
        refusal(&|s| {
            s.preparation.kind = PreparationKind::ObliqueRain;
            s.preparation.vacancies = 0.0;
            s.preparation.vx_over_sqrt_gd = 11.0;
        })
        .starts_with("preparation.vx_over_sqrt_gd: must be a number in [-10, 10], got 11.0")
    );
    let e = Scene::from_toml("version = 1\n[preparation]\nkind = \"shaken\"\n").unwrap_err().to_string();
    assert!(e.starts_with("preparation.kind: unknown variant `shaken`"), "{e}");
    assert!(refusal(&|s| s.preparation.shear_strain = 0.3).contains("applies only to preparation.kind = \"sheared\""));
    let sheared = |gamma: f64| {
        let mut s = Scene::preset("paper-100-sheared").unwrap();
        s.preparation.shear_strain = gamma;
        s.validate().err().map(|e| e.to_string())
    };
    assert_eq!(sheared(-1.0), None);
    for gamma in [0.0, 1.5, -1.01, f64::NAN] {
        let e = sheared(gamma).unwrap();
        assert!(e.starts_with("preparation.shear_strain: must be a number in [-1, 1] other than 0"), "{e}");
    }
    let e = Scene::from_toml("version = 1\n[preparation]\nkindd = \"crystal\"\n").unwrap_err().to_string();
    assert!(e.starts_with("preparation.kindd: unknown key"), "{e}");
    // The CLI: exit 2, one line naming the key.
    let dir = std::env::temp_dir().join(format!("granresp-prep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    std::fs::write(&f, "version = 1\n[preparation]\nkind = \"crystal\"\nvacancies = -0.1\n").unwrap();
    let out = common::granresp(&[
        "deposit",
        "--scene",
        f.to_str().unwrap(),
        "--seed",
        "1",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("preparation.vacancies: must be a number in [0, 0.25], got -0.1"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_isotropic_compression_loads_the_packing_isotropically_and_relaxes_to_a_static_layer() {
    let scene = Scene::preset("paper-400-compressed").unwrap();
    let mut layer = Layer::prepare(&scene, 1).unwrap();
    let Layer { scene: s, rng, world, .. } = &mut layer;
    let r = with_world!(world, w => compress(w, s, rng));
    eprintln!("{r:?}");
    // The servo ended with both normal stresses at the pressure asked for.
    assert!(r.reached, "{r:?}");
    for sigma in [r.stress.sigma_xx, r.stress.sigma_zz] {
        assert!((sigma / r.pressure_target - 1.0).abs() <= 0.05, "{r:?}");
    }
    // Sum rule of a static box: the virial's sigma_zz is the top wall's force per width.
    assert!((r.stress.sigma_zz - r.wall_pressure).abs() <= 1e-3 * r.wall_pressure, "{r:?}");
    let out = layer.deposit(&mut |_| {}).unwrap();
    check_static(&layer, &out, &scene);
    // The released layer keeps its narrower box, on a fresh bottom line of the rain's rule at
    // y = 0: side by side with equal gaps below 2 Rmin, spanning the width.
    let (width, mut line) = with_world!(&layer.world, w => {
        let g = w.grains();
        (w.width(), (0..g.len()).filter(|&k| g.is_fixed(k)).map(|k| (g.x[k], g.y[k], g.r[k])).collect::<Vec<_>>())
    });
    assert_eq!(width.to_bits(), r.width_end.to_bits());
    assert!(width < 0.9 * scene.width(), "width {width} against the grid's {}", scene.width());
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gaps: Vec<f64> = line.windows(2).map(|p| p[1].0 - p[0].0 - p[0].2 - p[1].2).collect();
    let spanned: f64 = line.iter().map(|b| 2.0 * b.2).sum::<f64>() + gaps[0] * line.len() as f64;
    assert!(line.iter().all(|b| b.1 == 0.0), "{line:?}");
    assert!(
        gaps.iter().all(|&g| (g - gaps[0]).abs() < 1e-9 && (0.0..2.0 * scene.grains.r_min).contains(&g)),
        "{gaps:?}"
    );
    assert!((spanned - width).abs() < 1e-9 * width, "{spanned} against {width}");
    // A dense frictional packing: jammed disks lie between random loose and random close packing.
    let (h, phi) = with_world!(&layer.world, w => {
        let h = w.grains().y.iter().cloned().fold(0.0, f64::max);
        (h, strip_area_fraction(w.grains(), width, 0.25 * h, 0.75 * h))
    });
    let rain = deposited(&Scene::preset("paper-400").unwrap(), 1);
    let phi_rain = with_world!(&rain.world, w => {
        let h = w.grains().y.iter().cloned().fold(0.0, f64::max);
        strip_area_fraction(w.grains(), w.width(), 0.25 * h, 0.75 * h)
    });
    eprintln!("area fraction {phi} (rain {phi_rain}), h {h}, fabric {:?}", layer_fabric(&layer));
    assert!((0.76..0.86).contains(&phi), "area fraction {phi}");
    // The checkpoint keeps the box: loaded, it has the same width and writes the same bytes.
    let bytes = checkpoint::to_bytes(&layer);
    let back = checkpoint::from_bytes(&bytes, "compressed").unwrap();
    assert_eq!(with_world!(&back.world, w => w.width()).to_bits(), width.to_bits());
    assert_eq!(checkpoint::to_bytes(&back), bytes);
}
