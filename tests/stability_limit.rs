//! The time step's stability limits against numbers that do not come from the code: the
//! integrator's damped-oscillator limit found by running the engine on either side of it,
//! the extreme modes of small contact networks solved by hand, and a stack of grains whose
//! network limit (not its pair limit) is where the engine turns unstable.

mod common;

use granresp::engine::{Frictionless, NetworkModes, TimeStep, World, damped_step_limit};
use granresp::scene::Scene;

const R: f64 = 0.5;

/// Frictionless equal disks of radius `R`, gravity 1, the dashpot unclipped (so the motion
/// stays linear), damping ratio `zeta`.
fn scene(zeta: f64) -> Scene {
    let mut s = Scene::default();
    s.contact.mu = 0.0;
    s.contact.zeta = zeta;
    s.contact.limit_damping = false;
    s.grains.r_min = R;
    s.grains.r_max = R;
    s.layer.width = 20.0;
    s
}

/// A column of `n` mobile grains on one fixed grain (all at x = 5: the forces stay vertical),
/// each pushed `1e-6` below its static height, stepped at `dt`; returns the largest vertical
/// speed over the last tenth of `steps` against that of the first ten steps (an unstable
/// motion grows until the contacts open, and then bounces).
fn growth(zeta: f64, n: u32, dt: f64, steps: u64) -> f64 {
    let s = scene(zeta);
    let kn = s.contact.kn;
    let m = common::disk_mass(1.0, R);
    // Static overlaps: the contact under grain k (0 = lowest) carries (n - k) weights.
    let mut y = 0.0;
    let mut recs = vec![common::fixed(0, 5.0, 0.0, R)];
    for k in 0..n {
        y += 2.0 * R - (n - k) as f64 * m * s.gravity.g / kn - 1e-6;
        recs.push(common::mobile(k + 1, 5.0, y, R, 0.0, 0.0, 0.0));
    }
    let mut w: World<Frictionless> = common::world(&s, &recs);
    let ts = *w.time_step();
    w.set_time_step(TimeStep { dt, ..ts });
    let speed = |w: &World<Frictionless>| w.grains().vy.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let (mut early, mut late) = (0.0f64, 0.0f64);
    for step in 0..steps {
        w.step();
        if step < 10 {
            early = early.max(speed(&w));
        } else if step >= steps - steps / 10 {
            late = late.max(speed(&w));
        }
    }
    late / early
}

#[test]
fn one_damped_contact_is_stable_just_below_the_integrators_limit_and_not_above() {
    // One grain on a fixed grain: omega^2 = kn / m, c = 2 zeta omega (m_eff = m).
    let m = common::disk_mass(1.0, R);
    for zeta in [0.1, 0.5, 1.0, 3.0] {
        let kn = scene(zeta).contact.kn;
        let omega = (kn / m).sqrt();
        let limit = damped_step_limit(omega * omega, 2.0 * zeta * omega);
        // The closed form of the doc comment, 2 (sqrt(1 + 4 zeta^2) - 2 zeta) / omega.
        let closed = 2.0 * ((1.0 + 4.0 * zeta * zeta).sqrt() - 2.0 * zeta) / omega;
        assert!((limit - closed).abs() < 1e-12 * closed, "zeta {zeta}: {limit} vs {closed}");
        let below = growth(zeta, 1, 0.97 * limit, 4000);
        let above = growth(zeta, 1, 1.03 * limit, 4000);
        println!("zeta {zeta}: omega dt limit {:.4}; growth at 0.97: {below:.3e}, at 1.03: {above:.3e}", omega * limit);
        assert!(below < 1.0, "zeta {zeta}: grows just below the limit ({below:.3e})");
        assert!(above > 1e2, "zeta {zeta}: does not grow just above the limit ({above:.3e})");
    }
}

#[test]
fn the_scenes_pair_limit_is_the_integrators_limit_of_its_stiffest_pair() {
    // Frictionless paper grains: the normal mode of the two lightest grains sets the limit.
    let mut s = Scene::default();
    s.contact.mu = 0.0;
    let ts = s.validate().unwrap().dynamics.time_step;
    let m_eff = common::disk_mass(1.0, s.grains.r_min) / 2.0;
    let omega = (s.contact.kn / m_eff).sqrt();
    let zeta = s.contact.zeta;
    let expected = 2.0 * ((1.0 + 4.0 * zeta * zeta).sqrt() - 2.0 * zeta) / omega;
    assert!((ts.limit - expected).abs() < 1e-12 * expected, "{} vs {expected}", ts.limit);
    // At zeta = 1 that is t_c / (pi / (2 (sqrt 5 - 2))) = t_c / 6.654.
    assert!((ts.t_c / ts.limit - 6.654).abs() < 1e-3, "t_c / limit = {}", ts.t_c / ts.limit);
}

/// The stack of two grains on a fixed one, by hand: with `k = kn / m`,
/// `M^-1 K = k [[2, -1], [-1, 1]]`, largest eigenvalue `k (3 + sqrt 5) / 2`; the lower contact's
/// dashpot is `2 zeta sqrt(m kn)` (the fixed grain's mass is infinite), the upper one's
/// `2 zeta sqrt(m kn / 2)`, so `M^-1 C = (2 zeta sqrt k) [[1 + s, -s], [-s, s]]` with `s = 1/sqrt 2`.
#[test]
fn the_network_modes_of_a_two_grain_stack_are_the_hand_solved_ones() {
    let zeta = 1.0;
    let s = scene(zeta);
    let m = common::disk_mass(1.0, R);
    let k = s.contact.kn / m;
    let recs = [
        common::fixed(0, 5.0, 0.0, R),
        common::mobile(1, 5.0, 2.0 * R - 2.0 * m / s.contact.kn, R, 0.0, 0.0, 0.0),
        common::mobile(2, 5.0, 4.0 * R - 3.0 * m / s.contact.kn, R, 0.0, 0.0, 0.0),
    ];
    let w: World<Frictionless> = common::world(&s, &recs);
    let modes = NetworkModes::of(&w);
    let stiffness = k * (3.0 + 5f64.sqrt()) / 2.0;
    let sq = std::f64::consts::FRAC_1_SQRT_2;
    // Largest eigenvalue of [[1 + s, -s], [-s, s]]: (1 + 2s)/2 + sqrt((1/2)^2 + s^2).
    let damping = 2.0 * zeta * k.sqrt() * ((1.0 + 2.0 * sq) / 2.0 + (0.25 + sq * sq).sqrt());
    assert!((modes.stiffness / stiffness - 1.0).abs() < 1e-9, "{} vs {stiffness}", modes.stiffness);
    assert!((modes.damping / damping - 1.0).abs() < 1e-9, "{} vs {damping}", modes.damping);
}

#[test]
fn a_grain_on_two_fixed_grains_has_the_hand_solved_modes() {
    // Contacts at +-30 degrees from the vertical: K / m = (kn/m) diag(2 sin^2, 2 cos^2).
    let s = scene(0.5);
    let m = common::disk_mass(1.0, R);
    let (c, d) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let branch = 2.0 * R - 1e-4;
    let recs = [
        common::fixed(0, 5.0 - branch * d, 0.0, R),
        common::fixed(1, 5.0 + branch * d, 0.0, R),
        common::mobile(2, 5.0, branch * c, R, 0.0, 0.0, 0.0),
    ];
    let w: World<Frictionless> = common::world(&s, &recs);
    let modes = NetworkModes::of(&w);
    let k = s.contact.kn / m;
    assert!((modes.stiffness / (2.0 * c * c * k) - 1.0).abs() < 1e-9, "{}", modes.stiffness);
    let gn = 2.0 * s.contact.zeta * (m * s.contact.kn).sqrt();
    assert!((modes.damping / (2.0 * c * c * gn / m) - 1.0).abs() < 1e-9, "{}", modes.damping);
}

#[test]
fn a_stack_is_unstable_between_its_network_limit_and_its_pair_limit() {
    // A column of eight grains: the network is stiffer and more damped than one contact, so it
    // turns unstable far below the one-contact limit (the scene's own check) and exactly
    // where the network's modes put it.
    let zeta = 1.0;
    let s = scene(zeta);
    let m = common::disk_mass(1.0, R);
    let omega = (s.contact.kn / m).sqrt();
    let pair = damped_step_limit(omega * omega, 2.0 * zeta * omega);
    let n = 8;
    let recs: Vec<_> = std::iter::once(common::fixed(0, 5.0, 0.0, R))
        .chain((1..=n).map(|k| common::mobile(k, 5.0, k as f64 * (2.0 * R - 1e-3), R, 0.0, 0.0, 0.0)))
        .collect();
    let w: World<Frictionless> = common::world(&s, &recs);
    let network = NetworkModes::of(&w).step_limit();
    println!("stack of {n}: network limit {network:.4e} = {:.3} of the pair limit {pair:.4e}", network / pair);
    assert!(network < 0.6 * pair, "network {network} vs pair {pair}");
    let below = growth(zeta, n, 0.95 * network, 20_000);
    let above = growth(zeta, n, 1.05 * network, 20_000);
    println!("growth at 0.95 of the network limit {below:.3e}, at 1.05 {above:.3e}");
    assert!(below < 1.0, "grows below the network limit ({below:.3e})");
    assert!(above > 1e2, "does not grow above the network limit ({above:.3e})");
}
