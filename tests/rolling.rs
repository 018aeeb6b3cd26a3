//! A spinning disk put down on a floor: it slides, friction spins it down and accelerates it
//! until it rolls without slipping.
//!
//! Setup: a disk of radius `r = 0.5` (`I = m r^2/2`) under gravity on a fixed grain of radius
//! `R_F = 1e6` (a floor flat to `d/R_F ~ 3e-5` over the distance `d` travelled), default
//! contact law (`mu = 0.5`, `kt = 750`, `zeta = 1`). The disk first settles without spin,
//! then gets `omega = omega0 = 10` (counter-clockwise) with zero translation.
//!
//! Analytic (rigid contact, flat floor). Slip velocity of the contact point `v_c = v + omega r`
//! starts at `omega0 r`; sliding friction `mu m g` gives `dv/dt = -mu g`,
//! `d(omega)/dt = -2 mu g/r`, so `v_c = omega0 r - 3 mu g t` and sliding stops at
//! `t_s = omega0 r/(3 mu g)`. The angular momentum about the contact line,
//! `I omega - m r v`, is conserved (friction acts on that line, gravity and the normal force
//! cancel), so rolling (`v = -omega r`) sets in with `omega_f = omega0/3`,
//! `v_f = -omega0 r/3`, having dissipated `(1/2) I omega0^2 - (1/2)(I + m r^2) omega_f^2 =
//! (2/3) (1/2) I omega0^2`, which is also the friction work `mu m g * int |v_c| dt =
//! mu m g (omega0 r) t_s/2`.
//!
//! Elastic corrections (analytic): the tangential spring is at the Coulomb limit
//! `s_lim = mu m g/kt` while sliding and oscillates undamped (`gt = 0`) afterwards at
//! `omega_t = sqrt(3 kt/m)`; its energy `<= kt s_lim^2/2 = 1e-4` is `3e-5` of the dissipated
//! energy; and while rolling, `int v_c dt = -(change of s)`, so the mean slip velocity over a
//! window `T` is at most `2 s_lim/T` (the instantaneous one oscillates by
//! `s_lim omega_t = 0.028`, 1.7% of `|v_f|`, so means over the window are compared).
mod common;

use granresp::engine::Frictional;
use granresp::engine::World;
use granresp::scene::Scene;

const R: f64 = 0.5;
const R_F: f64 = 1e6;
const OMEGA0: f64 = 10.0;
const X0: f64 = 500.0;

fn total_energy(w: &World<Frictional>) -> f64 {
    w.kinetic_energy() + w.potential_energy() + w.elastic_energy()
}

/// The contact of the disk (tag 0) with the floor: `(|ft|, sliding)`.
fn floor_contact(w: &World<Frictional>) -> (f64, bool) {
    let me = common::row(w, 0);
    let c = w.contacts().into_iter().find(|c| c.i == me || c.j == me).expect("the disk stays on the floor");
    (c.force.ft.abs(), c.force.sliding)
}

/// Checks, against the analytic values above:
/// - the contact slides from the spin-up until `t_s` (within 1%). Afterwards the undamped
///   tangential oscillation starts at the Coulomb limit (sliding just ended there), so it
///   touches the limit again at its turning points and may be flagged sliding there: such
///   microslips may only happen where `|v_c| <= s_lim omega_t^2 dt` (one step from a turning
///   point), and add up to at most `s_lim (omega_t dt)^2` per turning point, `T omega_t/pi`
///   of them in the window: checked;
/// - rolling without slipping: the mean of `v + omega r` over the window `T = 5` after
///   sliding stops is within 1e-3 of `|v_f|` (and within the kinematic bound `2 s_lim/T`);
/// - means over the window: `v = -omega0 r/3` and `omega = omega0/3` within 1e-3 relative;
/// - energy lost `E(0) - E(t)` (kinetic + gravitational + elastic) is `(2/3)(1/2) I omega0^2`
///   within 1%, and equals the friction work `sum |ft| |v_c| dt` over the sliding steps,
///   measured from the outputs, within 1%.
#[test]
fn spinning_disk_rolls_with_omega0_over_3() {
    let mut scene = Scene::default();
    scene.layer.width = 2.0 * X0;
    let (mu, kn, kt, g) = (scene.contact.mu, scene.contact.kn, scene.contact.kt, scene.gravity.g);
    let m = common::disk_mass(scene.grains.density, R);
    let inertia = 0.5 * m * R * R;
    let delta0 = m * g / kn;
    let recs = [common::mobile(0, X0, R - delta0, R, 0.0, 0.0, 0.0), common::fixed(1, X0, -R_F, R_F)];
    let mut w: World<Frictional> = common::world(&scene, &recs);
    let dt = w.dt();
    w.run(2000);
    let me = common::row(&w, 0);
    println!("settled: vx {:.2e}, vy {:.2e}, omega {:.2e}", w.grains().vx[me], w.grains().vy[me], w.grains().omega[me]);
    w.set_velocity(0, 0.0, 0.0, OMEGA0);
    let e0 = total_energy(&w);

    let t_s = OMEGA0 * R / (3.0 * mu * g);
    let s_lim = mu * m * g / kt;
    let window = 5.0;
    let window_steps = (window / dt).round() as u64;
    let omega_t = (3.0 * kt / m).sqrt();
    let (mut t_stick, mut friction_work) = (None, 0.0);
    let (mut micro_steps, mut micro_slip, mut micro_max) = (0u64, 0.0f64, 0.0f64);
    let (mut sum_v, mut sum_w, mut sum_vc, mut n_win) = (0.0, 0.0, 0.0, 0u64);
    let mut n = 0u64;
    while n_win < window_steps {
        w.step();
        n += 1;
        let me = common::row(&w, 0);
        let (v, om) = (w.grains().vx[me], w.grains().omega[me]);
        let vc = v + om * R;
        let (ft, sliding) = floor_contact(&w);
        if sliding {
            // Dissipated power: at the Coulomb limit the spring is held at s_lim, so all of
            // |ft v_c| is friction work (while sticking, ft v_c is reversible spring power).
            friction_work += ft * vc.abs() * dt;
        }
        match t_stick {
            None if !sliding => t_stick = Some(n as f64 * dt),
            None => {}
            Some(_) => {
                if sliding {
                    micro_steps += 1;
                    micro_slip += vc.abs() * dt;
                    micro_max = micro_max.max(vc.abs());
                }
                sum_v += v;
                sum_w += om;
                sum_vc += vc;
                n_win += 1;
            }
        }
        assert!(n < 10 * (t_s / dt) as u64, "never rolls");
    }
    let t_stick = t_stick.unwrap();
    let (v_mean, w_mean, vc_mean) = (sum_v / n_win as f64, sum_w / n_win as f64, sum_vc / n_win as f64);
    let (v_f, w_f) = (-OMEGA0 * R / 3.0, OMEGA0 / 3.0);
    let lost = e0 - total_energy(&w);
    let lost_analytic = (2.0 / 3.0) * 0.5 * inertia * OMEGA0 * OMEGA0;
    println!("sliding stops at t = {t_stick:.5} (analytic {t_s:.5}, rel err {:+.3e})", t_stick / t_s - 1.0);
    println!(
        "window means: v = {v_mean:.6} (analytic {v_f:.6}, rel err {:+.3e}), omega = {w_mean:.6} (analytic {w_f:.6}, rel err {:+.3e})",
        v_mean / v_f - 1.0,
        w_mean / w_f - 1.0
    );
    println!(
        "mean slip v + omega r = {vc_mean:+.3e} ({:+.3e} of |v_f|; kinematic bound 2 s_lim/T = {:.3e})",
        vc_mean / v_f.abs(),
        2.0 * s_lim / window
    );
    println!(
        "energy lost {lost:.6} (analytic {lost_analytic:.6}, rel err {:+.3e}); friction work {friction_work:.6} (rel to lost {:+.3e})",
        lost / lost_analytic - 1.0,
        friction_work / lost - 1.0
    );
    let turning_points = window * omega_t / std::f64::consts::PI;
    let slip_bound = turning_points * s_lim * (omega_t * dt).powi(2);
    println!(
        "rolling: {micro_steps} microslip steps, slip {micro_slip:.3e} (bound {slip_bound:.3e}), max |v_c| {micro_max:.3e} (bound {:.3e})",
        s_lim * omega_t * omega_t * dt
    );
    assert!(micro_max <= s_lim * omega_t * omega_t * dt, "slides at |v_c| = {micro_max:.3e} after rolling set in");
    assert!(micro_slip <= slip_bound, "slips {micro_slip:.3e} after rolling set in");
    assert!((t_stick / t_s - 1.0).abs() < 0.01, "sliding stops at {t_stick:.5}, analytic {t_s:.5}");
    assert!(vc_mean.abs() < 1e-3 * v_f.abs(), "mean slip {vc_mean:.3e}: not rolling");
    assert!(vc_mean.abs() <= 2.0 * s_lim / window * 1.01, "mean slip {vc_mean:.3e} above 2 s_lim/T");
    assert!((v_mean / v_f - 1.0).abs() < 1e-3, "v = {v_mean:.6}, analytic {v_f:.6}");
    assert!((w_mean / w_f - 1.0).abs() < 1e-3, "omega = {w_mean:.6}, analytic {w_f:.6}");
    assert!((lost / lost_analytic - 1.0).abs() < 0.01, "energy lost {lost:.6}, analytic {lost_analytic:.6}");
    assert!((friction_work / lost - 1.0).abs() < 0.01, "friction work {friction_work:.6} vs energy lost {lost:.6}");
}
