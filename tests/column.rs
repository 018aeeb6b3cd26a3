//! A static vertical column of `k` equal grains (`r = 0.5`) standing on one fixed grain under
//! gravity, default scene (frictional, `mu = 0.5`, `zeta = 1`), periodic width 20.
//!
//! Analytic: every centre has the same x, so every contact normal is exactly vertical and no
//! tangential force or torque arises (x is fixed by symmetry); at rest the forces on each
//! mobile grain balance, so the force on the fixed grain is the total weight `k m g`. Away from
//! rest, `F_bottom - k m g = -sum m_i a_i`: with the kinetic energy `K`, the velocities are at
//! most `sqrt(2K/m)` and the accelerations at most `omega_max sqrt(2K/m)` (`omega_max` the
//! fastest mode of the chain, below `2 sqrt(kn/(m/2)) = 101`), so `K <= 1e-20` bounds the
//! relative residual by `omega_max sqrt(2K/m)/g = 1.6e-8`: the 1e-6 criterion tests the force
//! sums, not the settling.
mod common;

use granresp::engine::Frictional;
use granresp::engine::World;
use granresp::scene::Scene;

const R: f64 = 0.5;
const X0: f64 = 10.0;

/// Settles a column of `k` grains dropped from touching positions (zero overlap, at rest)
/// until its kinetic energy is below `1e-20`; returns `(F_bottom, k m g, steps)`.
fn settle_column(k: u32) -> (f64, f64, u64) {
    let mut scene = Scene::default();
    scene.layer.width = 20.0;
    let mut recs = vec![common::fixed(k, X0, 0.0, R)];
    recs.extend((0..k).map(|t| common::mobile(t, X0, (t + 1) as f64 * 2.0 * R, R, 0.0, 0.0, 0.0)));
    let mut w: World<Frictional> = common::world(&scene, &recs);
    let weight = k as f64 * common::disk_mass(scene.grains.density, R) * scene.gravity.g;
    let mut steps = 0u64;
    loop {
        w.run(1000);
        steps += 1000;
        assert!(
            w.last_counts().sliding == 0 && w.contacts().iter().all(|c| c.force.ft == 0.0),
            "tangential force in a symmetric column"
        );
        assert_eq!(w.last_counts().touching, k, "column of {k} must have {k} contacts");
        if w.kinetic_energy() < 1e-20 {
            break;
        }
        assert!(steps < 1_000_000, "column of {k} does not settle: K = {:.3e}", w.kinetic_energy());
    }
    for t in 0..k {
        let row = common::row(&w, t);
        assert_eq!(w.grains().x[row], X0, "grain {t} left the axis");
    }
    (w.bottom_force(), weight, steps)
}

/// `F_bottom = k m g` within 1e-6 relative for `k = 1, 3, 6`, after settling to `K < 1e-20`.
#[test]
fn bottom_force_equals_column_weight() {
    for k in [1, 3, 6] {
        let (f, weight, steps) = settle_column(k);
        let err = f / weight - 1.0;
        println!("k = {k}: settled in {steps} steps, F_bottom = {f:.15}, k m g = {weight:.15}, rel err {err:+.3e}");
        assert!(err.abs() < 1e-6, "k = {k}: bottom force {f} vs weight {weight}");
    }
}
