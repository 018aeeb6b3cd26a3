//! Every per-grain store goes through the one Permutation and histories follow the pair of
//! tags: re-sorting and rebuilding every step must follow the trajectory of a run that
//! re-sorts every 50 steps, to rounding (the summation order of forces changes).

use granresp::engine::Frictional;
use granresp::engine::{AnyWorld, World};
use granresp::protocol::layer::Layer;
use granresp::scene::Scene;

fn dense_world() -> World<Frictional> {
    let scene = Scene::preset("paper-100").unwrap();
    let layer = Layer::prepare(&scene, 7).unwrap();
    let AnyWorld::Frictional(mut w) = layer.world else { unreachable!() };
    // Fall and pile up: after 15000 steps the layer is dense and still moving.
    w.run(15_000);
    w
}

#[test]
fn resort_every_step_follows_the_same_trajectory() {
    let start = dense_world();
    let contacts = start.contacts().len();
    assert!(contacts > 150, "the layer should be dense, {contacts} contacts");
    let mut every_step = start.clone();
    let mut every_50 = start.clone();
    for k in 0..2000 {
        every_step.step();
        every_step.rebuild(true);
        every_50.step();
        if k % 50 == 49 {
            every_50.rebuild(true);
        }
    }
    assert!(every_step.counters().sorts >= 2000);
    let (a, b) = (every_step.grains(), every_50.grains());
    let mut worst = 0.0f64;
    for tag in 0..a.len() {
        let (ra, rb) = (a.row_of[tag] as usize, b.row_of[tag] as usize);
        for (u, v) in [(a.x[ra], b.x[rb]), (a.y[ra], b.y[rb])] {
            worst = worst.max((u - v).abs() / u.abs().max(1.0));
        }
    }
    assert!(worst < 1e-9, "positions differ by {worst:e} relative");
    // A history that went missing would show as a difference far above rounding, and so
    // would a store left out of the permutation; check the tangential histories agree too.
    let hist = |w: &World<Frictional>| -> Vec<(u64, f64)> {
        w.histories().into_iter().filter(|h| h.1 != 0.0).map(|(key, s, _)| (key, s)).collect()
    };
    let (ha, hb) = (hist(&every_step), hist(&every_50));
    assert_eq!(ha.len(), hb.len());
    for ((ka, sa), (kb, sb)) in ha.iter().zip(&hb) {
        assert_eq!(ka, kb);
        assert!((sa - sb).abs() <= 1e-9 * sa.abs().max(1e-6), "history {sa} vs {sb}");
    }
}
