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
    let setup = ResponseSetup {
        f0: 5.0 * scene.mean_weight(),
        depths_over_h: vec![0.25, 0.5, 0.75, 1.0],
        window_over_z: 0.77,
    };
    let (reference, rs) = prepare_reference(w.clone(), &scene, &setup).unwrap();
    let points = overload_points(&reference.world.grains, scene.width(), 6.0);
    assert!(points.len() >= 3, "{} points", points.len());
    for &p in &points[..3] {
        let (r, _) = respond_point(&reference, &rs, &setup, p).unwrap();
        for d in &r.depths {
            eprintln!("point {p} depth {} steps {} residual {:e} horizontal {:e}", d.depth_over_h, r.steps, d.sum_rule_residual, d.horizontal_residual);
            assert!(d.sum_rule_residual < scene.overload.sum_rule_tol);
            assert!(d.horizontal_residual < scene.overload.sum_rule_tol);
        }
    }
}
