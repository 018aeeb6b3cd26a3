//! Rain-like deposition of the paper's smallest layers (SPEC section 4): all five criteria
//! hold at the end, checked here from the raw state, not from the criteria report.

use granresp::engine::AnyWorld;
use granresp::io::checkpoint;
use granresp::protocol::layer::Layer;
use granresp::protocol::{Tolerances, run_to_equilibrium};
use granresp::scene::Scene;
use granresp::with_world;
use std::f64::consts::PI;

fn deposit(preset: &str, seed: u64, threads: usize) -> Layer {
    let scene = Scene::preset(preset).unwrap();
    let mut layer = Layer::prepare(&scene, seed).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        with_world!(&mut layer.world, w => run_to_equilibrium(w, &Tolerances::deposition(&scene), 0.0, &mut |_| {}).unwrap());
    });
    layer
}

/// Checks the static layer against numbers computed here from the grains and contacts:
/// total weight `sum rho pi r^2 g`, contact counts, Coulomb inequality, kinetic energy.
fn check_static(layer: &Layer) {
    let scene = &layer.scene;
    let AnyWorld::Frictional(w) = &layer.world else { panic!("paper presets are frictional") };
    let g = &w.grains();
    let weight: f64 = (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .map(|k| scene.grains.density * PI * g.r[k] * g.r[k] * scene.gravity.g)
        .sum();
    let bottom = w.bottom_force();
    let rel = (bottom - weight).abs() / weight;
    assert!(rel <= scene.equilibrium.bottom_force_tol, "bottom force {bottom} vs weight {weight}: {rel:e}");
    let contacts = w.contacts();
    let mut count = vec![0; g.len()];
    for c in &contacts {
        count[c.i] += 1;
        count[c.j] += 1;
        assert!(c.force.f_n > 0.0, "a listed contact carries no compression");
        assert!(c.force.ft.abs() < scene.contact.mu * c.force.f_n, "a contact is at the Coulomb limit");
    }
    for k in (0..g.len()).filter(|&k| !g.is_fixed(k)) {
        assert!(count[k] >= 2, "grain {} has {} contacts", g.tag[k], count[k]);
    }
    let mean_weight_d = scene.mean_weight() * scene.mean_diameter();
    let n_mobile = scene.n_mobile() as f64;
    let ke: f64 = (0..g.len())
        .filter(|&k| !g.is_fixed(k))
        .map(|k| {
            let m = scene.grains.density * PI * g.r[k] * g.r[k];
            0.5 * m * (g.vx[k].powi(2) + g.vy[k].powi(2)) + 0.25 * m * g.r[k] * g.r[k] * g.omega[k].powi(2)
        })
        .sum();
    assert!(ke / n_mobile / mean_weight_d <= scene.equilibrium.kinetic_energy_tol);
}

#[test]
fn paper_100_deposits_static_and_identically_on_one_and_two_threads() {
    let one = deposit("paper-100", 3, 1);
    check_static(&one);
    let two = deposit("paper-100", 3, 2);
    assert_eq!(checkpoint::to_bytes(&one), checkpoint::to_bytes(&two));
}

#[test]
fn paper_400_deposits_static() {
    check_static(&deposit("paper-400", 1, 2));
}

#[test]
fn different_seeds_give_different_layers() {
    let a = deposit("paper-100", 1, 1);
    let b = deposit("paper-100", 2, 1);
    assert_ne!(checkpoint::to_bytes(&a), checkpoint::to_bytes(&b));
}

/// A layer too soft for its weight (kn = 10: the bottom overlaps reach several radii) stops
/// with a blow-up message naming the likely cause, not a panic.
#[test]
fn too_soft_a_layer_stops_with_a_blow_up_message() {
    let mut scene = Scene::preset("paper-100").unwrap();
    scene.contact.kn = 10.0;
    scene.contact.kt = 7.5;
    let mut layer = Layer::prepare(&scene, 1).unwrap();
    let err = layer.deposit(&mut |_| {}).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("blew up") && msg.contains("overlap") && msg.contains("likely cause"), "{msg}");
}
