//! The probe operator (one sparse matrix for every window at every depth) gives the line-probe
//! profiles of the direct path, to rounding.

use faer::MatRef;
use granresp::engine::AnyWorld;
use granresp::protocol::layer::Layer;
use granresp::protocol::{Tolerances, run_to_equilibrium};
use granresp::response::overload::{ResponseSetup, measure, prepare_reference, respond_point};
use granresp::response::surface::overload_points;
use granresp::scene::Scene;
use granresp::stress::operator::{ProbeOperator, force_columns};

#[test]
fn probe_operator_equals_direct_line_probes_on_paper_100() {
    let scene = Scene::preset("paper-100").unwrap();
    let mut layer = Layer::prepare(&scene, 2).unwrap();
    let AnyWorld::Frictional(w) = &mut layer.world else { unreachable!() };
    run_to_equilibrium(w, &Tolerances::deposition(&scene), 0.0, &mut |_| {}).unwrap();
    let setup =
        ResponseSetup { f0: 5.0 * scene.mean_weight(), depths_over_h: vec![0.25, 0.5, 0.75, 1.0], window_over_z: 0.77 };
    let (r, rs) = prepare_reference(w.clone(), &scene, &setup).unwrap();
    let tag = overload_points(&r.world.grains, scene.width(), 6.0)[0];
    let (_, loaded) = respond_point(&r, &rs, &setup, tag).unwrap();
    let x0 = r.world.grains.x[r.world.grains.row_of[tag as usize] as usize];
    let contacts = loaded.contacts();
    let direct = measure(&r, &loaded.grains, &contacts, &[tag], x0, setup.f0, 0.77);
    let op = ProbeOperator::build(&r, &loaded.grains, &contacts, &[tag], x0, 0.77);
    let f = force_columns(&contacts);
    let prof = op.apply(MatRef::from_column_major_slice(&f, f.len(), 1));
    let mut worst = 0.0f64;
    for (d, dp) in direct.iter().enumerate() {
        assert_eq!(op.grid, dp.grid);
        let [zz, xz, xx] = op.block(&prof, d, 0);
        let scale = dp.szz_loaded.iter().chain(&dp.sxx_loaded).fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in [(&zz, &dp.szz_loaded), (&xz, &dp.sxz_loaded), (&xx, &dp.sxx_loaded)] {
            for (u, v) in a.iter().zip(b.iter()) {
                worst = worst.max((u - v).abs() / scale);
            }
        }
    }
    eprintln!("largest difference: {worst:.2e} of the largest stress");
    assert!(worst < 1e-12, "{worst:e}");
}
