//! Overload responses measured with line probes (SPEC sections 5-7).

use granresp::engine::AnyWorld;
use granresp::layer::Layer;
use granresp::protocol::run_to_equilibrium;
use granresp::response::overload::{ResponseSetup, prepare_reference, respond_point};
use granresp::response::surface::overload_points;
use granresp::scene::Scene;

#[test]
fn sum_rule_holds_at_every_depth_of_a_paper_100_layer() {
    let scene = Scene::preset("paper-100").unwrap();
    let mut layer = Layer::prepare(&scene, 1).unwrap();
    let AnyWorld::Frictional(w) = &mut layer.world else { unreachable!() };
    run_to_equilibrium(w, &scene, 0.0, &mut |_| {}).unwrap();
    let setup =
        ResponseSetup { f0: 5.0 * scene.mean_weight(), depths_over_h: vec![0.25, 0.5, 0.75, 1.0], window_over_z: 0.77 };
    let (reference, rs) = prepare_reference(w.clone(), &scene, &setup).unwrap();
    let points = overload_points(&reference.world.grains, scene.width(), 6.0);
    assert!(points.len() >= 3, "{} points", points.len());
    for &p in &points[..3] {
        let (r, _) = respond_point(&reference, &rs, &setup, p).unwrap();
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

use granresp::grains::GrainRecord;
use granresp::protocol::realization_rng;

/// A triangular crystal of equal disks on a fixed row, symmetric about the column of the
/// overloaded grain: the response must be mirror symmetric, `d sigma_zz(x) = d sigma_zz(-x)`,
/// `d sigma_xx(x) = d sigma_xx(-x)`, `d sigma_xz(x) = -d sigma_xz(-x)`.
#[test]
fn a_mirror_symmetric_crystal_gives_a_mirror_symmetric_response() {
    let (r, cols, rows) = (0.5, 24usize, 8usize);
    let width = cols as f64 * 2.0 * r;
    let dy = 3f64.sqrt() * r;
    let mut recs = Vec::new();
    for row in 0..rows {
        for c in 0..cols {
            let shift = if row % 2 == 0 { r } else { 0.0 };
            recs.push((c as f64 * 2.0 * r + shift, (row + 1) as f64 * dy, false));
        }
    }
    for c in 0..cols {
        recs.push((c as f64 * 2.0 * r, 0.0, true));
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
    let AnyWorld::Frictional(w) = &mut layer.world else { unreachable!() };
    run_to_equilibrium(w, &scene, 0.0, &mut |_| {}).unwrap();
    let setup =
        ResponseSetup { f0: 5.0 * std::f64::consts::PI * r * r, depths_over_h: vec![0.5, 1.0], window_over_z: 0.77 };
    let (reference, rs) = prepare_reference(w.clone(), &scene, &setup).unwrap();
    // The top row (odd index 7) has grains at x = 2 r c: overload the one at the middle.
    let top = ((rows - 1) * cols + cols / 2) as u32;
    let (p, _) = respond_point(&reference, &rs, &setup, top).unwrap();
    let mut worst = 0.0f64;
    let mut ref_worst = 0.0f64;
    for d in &p.depths {
        let idx = |k: i32| d.grid.iter().position(|&g| g == k);
        let resp = |a: &[f64], b: &[f64], n: usize| a[n] - b[n];
        let peak = d.szz_loaded.iter().zip(&d.szz_unloaded).map(|(l, u)| (l - u).abs()).fold(0.0, f64::max);
        assert!(peak > 0.1 * setup.f0 / reference.geometry.h, "no response at depth {}", d.depth_over_h);
        for &k in &d.grid {
            let (Some(a), Some(b)) = (idx(k), idx(-k)) else { continue };
            let zz = (resp(&d.szz_loaded, &d.szz_unloaded, a), resp(&d.szz_loaded, &d.szz_unloaded, b));
            let xz = (resp(&d.sxz_loaded, &d.sxz_unloaded, a), resp(&d.sxz_loaded, &d.sxz_unloaded, b));
            let xx = (resp(&d.sxx_loaded, &d.sxx_unloaded, a), resp(&d.sxx_loaded, &d.sxx_unloaded, b));
            // The unloaded crystal is symmetric to rounding (measured 3e-13 of the peak). The
            // loaded one only to 5.5e-4 (measured): contacts that reach the Coulomb limit in
            // mirror pairs slip in an order that rounding decides, and a stricter equilibrium
            // does not shrink it (sum_rule_tol 1e-3: 3.9e-4). A broken construction (a store
            // out of order, a wrong sign, a one-sided probe) gives O(1) asymmetries.
            assert!((d.szz_unloaded[a] - d.szz_unloaded[b]).abs() < 1e-9 * peak, "unloaded sigma_zz at k = {k}");
            let tol = 1e-3 * peak;
            ref_worst = ref_worst.max((d.szz_unloaded[a] - d.szz_unloaded[b]).abs() / peak);
            worst = worst.max((zz.0 - zz.1).abs().max((xz.0 + xz.1).abs()).max((xx.0 - xx.1).abs()) / peak);
            assert!((zz.0 - zz.1).abs() < tol, "sigma_zz at k = {k}, depth {}: {zz:?}", d.depth_over_h);
            assert!((xz.0 + xz.1).abs() < tol, "sigma_xz at k = {k}, depth {}: {xz:?}", d.depth_over_h);
            assert!((xx.0 - xx.1).abs() < tol, "sigma_xx at k = {k}, depth {}: {xx:?}", d.depth_over_h);
        }
    }
    eprintln!("largest mirror asymmetry: {worst:.2e} of the peak; of the unloaded layer {ref_worst:.2e}");
}
