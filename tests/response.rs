//! Overload responses measured with line probes (SPEC sections 5-7).

mod common;

use granresp::protocol::Layer;
use granresp::response::overload::{ResponseSetup, prepare_reference, respond_point};
use granresp::response::surface::overload_points;
use granresp::scene::Scene;

#[test]
fn sum_rule_holds_at_every_depth_of_a_paper_100_layer() {
    let (reference, scene, setup) = common::paper_reference("paper-100", 1, 5.0, &[0.25, 0.5, 0.75, 1.0]);
    let points = overload_points(reference.world.grains(), scene.width(), 6.0);
    assert!(points.len() >= 3, "{} points", points.len());
    for &p in &points[..3] {
        let (r, _) = respond_point(&reference, &setup, p).unwrap();
        for d in &r.depths {
            eprintln!(
                "point {p} depth {} steps {} residual {:e} horizontal {:e}",
                d.depth_over_h, r.steps, d.sum_rule_residual, d.horizontal_residual
            );
            assert!(d.sum_rule_residual < scene.overload.sum_rule_tol);
            assert!(d.horizontal_residual < scene.overload.sum_rule_tol);
        }
    }
}

use granresp::engine::GrainRecord;
use granresp::protocol::realization_rng;

/// A triangular crystal of equal disks on a fixed row, relaxed as a response reference, and
/// the tag of the middle top grain (the mirror axis). Neighbours in a row are `a = 1 + 1/64`
/// apart (exact in binary, so the mirror images are exact): with `a = 2r` the rows would
/// touch horizontally at zero overlap, contacts whose existence rounding decides on each side
/// (measured: a 1.3e-4 asymmetric bottom response of the linear network); only the
/// diagonal neighbours touch, at distance 1, rows `sqrt(1 - a^2/4)` apart.
fn crystal() -> (granresp::response::overload::Reference<granresp::engine::Frictional>, Scene, ResponseSetup, u32) {
    let (r, cols, rows) = (0.5, 24usize, 8usize);
    let a = 1.0 + 1.0 / 64.0;
    let width = cols as f64 * a;
    let dy = (1.0 - 0.25 * a * a).sqrt();
    let mut recs = Vec::new();
    for row in 0..rows {
        for c in 0..cols {
            let shift = if row % 2 == 0 { 0.5 * a } else { 0.0 };
            recs.push((c as f64 * a + shift, (row + 1) as f64 * dy, false));
        }
    }
    for c in 0..cols {
        recs.push((c as f64 * a, 0.0, true));
    }
    let records: Vec<GrainRecord> = recs
        .iter()
        .enumerate()
        .map(|(k, &(x, y, fixed))| GrainRecord { tag: k as u32, x, y, r, vx: 0.0, vy: 0.0, omega: 0.0, fixed })
        .collect();
    let mut scene = Scene::default();
    scene.grains.r_min = r;
    scene.grains.r_max = r;
    scene.layer.width = width;
    scene.layer.n_rows = rows;
    scene.layer.n_cols = cols;
    let mut layer = Layer::from_records(&scene, 0, realization_rng(0), &records).unwrap();
    layer.deposit(&mut |_| {}).unwrap();
    let granresp::engine::AnyWorld::Frictional(w) = layer.world else { unreachable!() };
    let setup =
        ResponseSetup { f0: 5.0 * std::f64::consts::PI * r * r, ..common::paper_setup(&scene, 0.0, &[0.5, 1.0]) };
    let reference = prepare_reference(w, &scene, &setup).unwrap();
    // The top row (odd index 7) has grains at x = a c: overload the one at the middle.
    let top = ((rows - 1) * cols + cols / 2) as u32;
    (reference, scene, setup, top)
}

/// Largest `|a(k) - sign a(-k)|` over the grid, relative to the largest `|a|`.
fn mirror_asymmetry(grid: &[i32], a: &[f64], sign: f64) -> f64 {
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (n, &k) in grid.iter().enumerate() {
        if let Some(m) = grid.iter().position(|&g| g == -k) {
            worst = worst.max((a[n] - sign * a[m]).abs() / peak);
        }
    }
    worst
}

/// The crystal is symmetric about the column of the overloaded grain: the MD response must
/// be mirror symmetric, `d sigma_zz(x) = d sigma_zz(-x)`, `d sigma_xx(x) = d sigma_xx(-x)`,
/// `d sigma_xz(x) = -d sigma_xz(-x)`.
#[test]
fn a_mirror_symmetric_crystal_gives_a_mirror_symmetric_response() {
    let (reference, _, setup, top) = crystal();
    let (p, _) = respond_point(&reference, &setup, top).unwrap();
    let mut worst = 0.0f64;
    let mut ref_worst = 0.0f64;
    for d in &p.depths {
        let idx = |k: i32| d.grid.iter().position(|&g| g == k);
        let resp = |a: &[f64], b: &[f64], n: usize| a[n] - b[n];
        let peak = d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(l, u)| (l - u).abs()).fold(0.0, f64::max);
        assert!(peak > 0.1 * setup.f0 / reference.frame.geometry.h, "no response at depth {}", d.depth_over_h);
        for &k in &d.grid {
            let (Some(a), Some(b)) = (idx(k), idx(-k)) else { continue };
            let zz = (resp(&d.szz_loaded, &d.szz_unloaded, a), resp(&d.szz_loaded, &d.szz_unloaded, b));
            let xz = (resp(&d.sxz_loaded, &d.sxz_unloaded, a), resp(&d.sxz_loaded, &d.sxz_unloaded, b));
            let xx = (resp(&d.sxx_loaded, &d.sxx_unloaded, a), resp(&d.sxx_loaded, &d.sxx_unloaded, b));
            // Measured: the unloaded crystal is symmetric to 6e-16 of the peak, the response to
            // 1.2e-8 (rounding, amplified by the dynamics of the load). Bound 1e-6. A broken
            // construction (a store out of order, a wrong sign, a one-sided probe) gives O(1).
            assert!((d.szz_unloaded[a] - d.szz_unloaded[b]).abs() < 1e-9 * peak, "unloaded sigma_zz at k = {k}");
            let tol = 1e-6 * peak;
            ref_worst = ref_worst.max((d.szz_unloaded[a] - d.szz_unloaded[b]).abs() / peak);
            worst = worst.max((zz.0 - zz.1).abs().max((xz.0 + xz.1).abs()).max((xx.0 - xx.1).abs()) / peak);
            assert!((zz.0 - zz.1).abs() < tol, "sigma_zz at k = {k}, depth {}: {zz:?}", d.depth_over_h);
            assert!((xz.0 + xz.1).abs() < tol, "sigma_xz at k = {k}, depth {}: {xz:?}", d.depth_over_h);
            assert!((xx.0 - xx.1).abs() < tol, "sigma_xx at k = {k}, depth {}: {xx:?}", d.depth_over_h);
        }
    }
    eprintln!("largest mirror asymmetry: {worst:.2e} of the peak; of the unloaded layer {ref_worst:.2e}");
}

/// The linear response (stiffness matrix) of the crystal is mirror symmetric in all three
/// components to rounding: one linear solve of a symmetric network (measured 6e-15 of the
/// peak; bound 1e-12).
#[test]
fn the_linear_response_of_the_crystal_is_mirror_symmetric() {
    let (reference, _, setup, top) = crystal();
    let (points, _) = granresp::response::linear::linear_responses(&reference, &setup, &[top]).unwrap();
    for d in &points[0].depths {
        let delta = |l: &[f64], u: &[f64]| l.iter().zip(u).map(|(a, b)| a - b).collect::<Vec<f64>>();
        let zz = mirror_asymmetry(&d.grid, &delta(&d.szz_loaded, &d.szz_unloaded), 1.0);
        let xz = mirror_asymmetry(&d.grid, &delta(&d.sxz_loaded, &d.sxz_unloaded), -1.0);
        let xx = mirror_asymmetry(&d.grid, &delta(&d.sxx_loaded, &d.sxx_unloaded), 1.0);
        eprintln!("depth {}: asymmetry zz {zz:.1e} xz {xz:.1e} xx {xx:.1e}", d.depth_over_h);
        assert!(zz < 1e-12 && xz < 1e-12 && xx < 1e-12, "depth {}: {zz:e} {xz:e} {xx:e}", d.depth_over_h);
    }
}

/// The linear responses of every surface grain of a paper-100 layer satisfy the sum rule at
/// every depth to 1e-9 (they are exact equilibria of the solved network).
#[test]
fn linear_responses_satisfy_the_sum_rule_to_1e_9() {
    let (reference, scene, setup) = common::paper_reference("paper-100", 1, 5.0, &[0.25, 0.5, 0.75, 1.0]);
    let tags = granresp::response::surface::surface_grains(reference.world.grains(), scene.width());
    let (points, _) = granresp::response::linear::linear_responses(&reference, &setup, &tags).unwrap();
    assert_eq!(points.len(), tags.len());
    for p in &points {
        for d in &p.depths {
            assert!(d.sum_rule_residual < 1e-9 && d.horizontal_residual < 1e-9, "{} {}", p.tag, d.depth_over_h);
        }
    }
}

/// The response runs step at `overload.time_step_factor` (4) times the layer's `dt`, their ramp
/// and test interval divided by it: a quasi-static load ends in a static equilibrium that the
/// coarser step leaves the same unless the path slips differently. Four paper-100 points at
/// factors 1 (t_c/50, the protocol before) and 4 (t_c/12.5): each takes a quarter of the
/// steps (the same physical time); at least half of them end within 1e-4 of their bottom
/// peak of the t_c/50 state (the same equilibrium, to the solve's tolerance), and none
/// further than 7% of it, the ensemble's statistical error at N = 100 (README, Results: a
/// point whose path slips differently lands in a neighbouring equilibrium, measured 1.5%);
/// the factor-1 run keeps the layer's `dt`.
#[test]
fn the_coarser_response_time_step_ends_in_the_same_static_response() {
    let (scene, w) = common::deposited("paper-100", 1);
    let setup = common::paper_setup(&scene, 5.0, &[0.5, 1.0]);
    let mut fine_scene = scene.clone();
    fine_scene.overload.time_step_factor = 1.0;
    let coarse = prepare_reference(w.clone(), &scene, &setup).unwrap();
    let fine = prepare_reference(w.clone(), &fine_scene, &setup).unwrap();
    assert_eq!(fine.world.dt().to_bits(), w.dt().to_bits());
    assert!((coarse.world.dt() / w.dt() - 4.0).abs() < 1e-14);
    assert_eq!((fine.ramp_steps, coarse.ramp_steps), (10_000, 2_500));
    let points = overload_points(coarse.world.grains(), scene.width(), 6.0);
    assert_eq!(points.len(), 4);
    let delta = |d: &granresp::stress::profiles::DepthProfile| -> Vec<f64> {
        d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(l, u)| l - u).collect()
    };
    let mut diffs = Vec::new();
    for &p in &points {
        let (a, _) = respond_point(&fine, &setup, p).unwrap();
        let (b, _) = respond_point(&coarse, &setup, p).unwrap();
        let (da, db) = (delta(a.depths.last().unwrap()), delta(b.depths.last().unwrap()));
        let peak = da.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = da.iter().zip(&db).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / peak;
        let ratio = a.steps as f64 / b.steps as f64;
        eprintln!("point {p}: steps {} / {} = {ratio:.2}, max |diff| / peak = {diff:.2e}", a.steps, b.steps);
        assert!((3.5..=4.5).contains(&ratio), "point {p}: {ratio}");
        assert!(diff < 0.07, "point {p}: {diff:e} of the peak");
        diffs.push(diff);
    }
    let same = diffs.iter().filter(|&&d| d < 1e-4).count();
    assert!(2 * same >= diffs.len(), "{diffs:?}");
}

/// A disordered frictionless crystal at the default `overload.time_step_factor = 4` would
/// step at 1.3 times its contact network's stability limit (measured `t_c/16.5` against
/// `t_c/12.5`): its overload runs never came to rest (session 9). The reference lowers the
/// factor to the largest quarter below 0.8 of the network's limit, and every point ends in the
/// static response of the `t_c/50` protocol.
#[test]
fn a_crystal_whose_network_cannot_take_the_coarser_step_responds_at_a_lowered_one() {
    let scene = Scene::preset("crystal-100-disordered-frictionless").unwrap();
    let mut layer = Layer::prepare(&scene, 1).unwrap();
    layer.deposit(&mut |_| {}).unwrap();
    let granresp::engine::AnyWorld::Frictionless(w) = layer.world else { unreachable!("mu = 0") };
    let setup = common::paper_setup(&scene, 5.0, &[0.5, 1.0]);
    let mut fine_scene = scene.clone();
    fine_scene.overload.time_step_factor = 1.0;
    let coarse = prepare_reference(w.clone(), &scene, &setup).unwrap();
    let fine = prepare_reference(w.clone(), &fine_scene, &setup).unwrap();
    let limit = coarse.network_step_limit;
    eprintln!("network limit t_c/{:.2}, factor {}", w.time_step().t_c / limit, coarse.time_step_factor);
    assert!(4.0 * w.dt() > limit, "the factor 4 step is below the network limit");
    let f = coarse.time_step_factor;
    assert!(f > 1.0 && f < 4.0 && f * w.dt() <= 0.8 * limit && (f + 0.25) * w.dt() > 0.8 * limit, "{f}");
    assert!((coarse.world.dt() / w.dt() - f).abs() < 1e-14);
    assert_eq!(fine.time_step_factor, 1.0);
    let delta = |d: &granresp::stress::profiles::DepthProfile| -> Vec<f64> {
        d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(l, u)| l - u).collect()
    };
    for p in overload_points(coarse.world.grains(), scene.width(), 6.0) {
        let (a, _) = respond_point(&fine, &setup, p).unwrap();
        let (b, _) = respond_point(&coarse, &setup, p).unwrap();
        let (da, db) = (delta(a.depths.last().unwrap()), delta(b.depths.last().unwrap()));
        let peak = da.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = da.iter().zip(&db).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / peak;
        eprintln!("point {p}: steps {} / {}, max |diff| / peak = {diff:.2e}", a.steps, b.steps);
        assert!(diff < 1e-6, "point {p}: {diff:e} of the peak");
    }
}
