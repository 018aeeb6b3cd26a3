//! Two-grain head-on normal collisions (no gravity, `mu = 0`, equal radii `r = 0.5`, so that the
//! automatic `dt = t_c / steps_per_contact` is that of this very pair) against the analytic
//! solution of the linear Kelvin-Voigt oscillator, with and without the `fn >= 0` clip.
//!
//! Analytic results (derived here, not taken from the code). Overlap `x(t)`, approach speed `v`,
//! `omega0 = sqrt(kn/m_eff)`, `s = sqrt(1 - zeta^2)`, `omega_d = omega0 s`:
//! `x = (v/omega_d) exp(-zeta omega0 t) sin(omega_d t)` while in contact.
//! - Unclipped (`limit_damping = false`): the contact ends at `x = 0`, `omega_d t = pi`:
//!   `e = exp(-pi zeta/s)`, duration `pi/omega_d`.
//! - Clipped (`limit_damping = true`, Schwager & Poeschel, Granular Matter 9 (2007) 465): the
//!   force `m_eff (omega0^2 x + 2 zeta omega0 x')` vanishes first at `phi_f = omega_d t_f` with
//!   `(1 - 2 zeta^2) sin(phi)/s + 2 zeta cos(phi) = 0`, i.e. `cos(phi_f) = 2 zeta^2 - 1`,
//!   `sin(phi_f) = 2 zeta s`: `phi_f = 2 arccos(zeta)` (in `(pi/2, pi)` for `zeta^2 < 1/2`, in
//!   `(0, pi/2]` above). There `x'(t_f) = -v exp(-zeta phi_f/s)` exactly (the bracket
//!   `cos - (zeta/s) sin` equals `-1`), so `e = exp(-2 zeta arccos(zeta)/s)`; the grains then
//!   fly apart freely from `x(t_f) = 2 zeta e v/omega0`, which takes `2 zeta/omega0` more, so
//!   the geometric duration is `(2 arccos(zeta)/s + 2 zeta)/omega0`.
//! - Critical damping, clipped (`zeta -> 1`, or directly `x = v t exp(-omega0 t)`): the force
//!   `m_eff omega0 v exp(-omega0 t) (2 - omega0 t)` vanishes at `t_f = 2/omega0`, not at 0,
//!   with `x' = -v e^-2`: the grains **do** rebound, `e = exp(-2) = 0.1353`, and the
//!   contact lasts `4/omega0`. "No rebound at zeta = 1" is true of the unclipped oscillator
//!   only (which never separates in finite time); the clipped one always separates.
//!
//! Measurement. Crossing times of `x = 0` are interpolated linearly between steps. The entry
//! lies on a force-free straight segment, and so does the clipped exit (the force is zero
//! from `t_f` on): no interpolation error; the unclipped exit, where the dashpot still pulls,
//! is off by at most `zeta (omega0 dt)^2/(4 pi) < 2.2e-4` of the duration. Per collision, the
//! Kelvin-Voigt force jumps from 0 to `gn v` at the first touch; with a fixed step the
//! impulse of that jump is sampled by the midpoint rule of the leapfrog, an error
//! `2 zeta omega0 dt (theta - 1/2)` of the relative velocity, `theta` the fraction of the
//! step spent in contact at the first sample. It has zero mean over `theta` and no
//! fixed-step scheme avoids it (`+-zeta omega0 dt = +-1.9%` at `zeta = 0.3`, `t_c/50`), so
//! the restitution and duration compared with the analytic values are averages over
//! `PHASES` entry phases spread uniformly over one step (midpoint rule in `theta`, exact for
//! the linear term); `per_collision_spread_is_the_onset_jump` checks that bound.
//!
//! The integrator hands the dashpots the predicted full-step velocity `v(n+1/2) + dt/2 a(n)`;
//! with the half-step velocity alone (an earlier version) the errors were first order, e.g.
//! `e` 13% low at `zeta = 0.7`; now they are second order (`restitution_error_is_second_order_in_dt`).
mod common;

use granresp::engine::Frictionless;
use granresp::engine::World;
use granresp::scene::Scene;
use std::f64::consts::PI;

/// Entry phases averaged over.
const PHASES: usize = 64;
/// Radius of both grains.
const R: f64 = 0.5;
/// Approach speed (the model is linear: the results are independent of it).
const V: f64 = 1.0;

/// Result of one collision.
struct Collision {
    /// Separation speed / approach speed (signed: positive when the grains fly apart).
    e: f64,
    /// Time with overlap > 0.
    duration: f64,
}

/// Phase-averaged results of one setting.
struct Averaged {
    e: f64,
    duration: f64,
    /// Per-phase restitutions.
    e_each: Vec<f64>,
    omega0: f64,
    dt: f64,
}

fn scene(zeta: f64, limit: bool, steps_per_contact: f64) -> Scene {
    let mut s = Scene::default();
    s.contact.zeta = zeta;
    s.contact.mu = 0.0;
    s.contact.limit_damping = limit;
    s.gravity.g = 0.0;
    s.layer.width = 50.0;
    s.grains.r_min = R;
    s.grains.r_max = R;
    s.numerics.steps_per_contact = steps_per_contact;
    s
}

/// One collision; the first touch happens `1 - phase` of a step before a force evaluation.
fn collide(scene: &Scene, phase: f64) -> Collision {
    let dt = common::dt_of(scene);
    let gap = (3.0 + phase) * V * dt;
    let recs = [
        common::mobile(0, 20.0, 5.0, R, 0.5 * V, 0.0, 0.0),
        common::mobile(1, 20.0 + 2.0 * R + gap, 5.0, R, -0.5 * V, 0.0, 0.0),
    ];
    let mut w = common::world::<Frictionless>(scene, &recs);
    let overlap = |w: &World<Frictionless>| {
        let (a, b) = (common::row(w, 0), common::row(w, 1));
        2.0 * R - (w.grains().x[b] - w.grains().x[a]).hypot(w.grains().y[b] - w.grains().y[a])
    };
    let (mut prev, mut t_in, mut t_out) = (overlap(&w), None, None);
    let t_c = PI / (scene.contact.kn / (0.5 * common::disk_mass(1.0, R))).sqrt();
    for n in 0..(20.0 * t_c / dt) as u64 {
        w.step();
        let d = overlap(&w);
        let t = n as f64 * dt;
        if t_in.is_none() && prev <= 0.0 && d > 0.0 {
            t_in = Some(t + dt * (-prev) / (d - prev));
        }
        if t_in.is_some() && prev > 0.0 && d <= 0.0 {
            t_out = Some(t + dt * prev / (prev - d));
            break;
        }
        prev = d;
    }
    let t_out = t_out.expect("the grains separate within 20 contact times");
    w.step(); // a free step after the exit: the velocities are final
    let (a, b) = (common::row(&w, 0), common::row(&w, 1));
    Collision { e: (w.grains().vx[b] - w.grains().vx[a]) / V, duration: t_out - t_in.unwrap() }
}

fn averaged(zeta: f64, limit: bool, steps_per_contact: f64) -> Averaged {
    let s = scene(zeta, limit, steps_per_contact);
    let dt = common::dt_of(&s);
    let omega0 = (s.contact.kn / (0.5 * common::disk_mass(s.grains.density, R))).sqrt();
    let runs: Vec<Collision> = (0..PHASES).map(|k| collide(&s, (k as f64 + 0.5) / PHASES as f64)).collect();
    let n = PHASES as f64;
    Averaged {
        e: runs.iter().map(|c| c.e).sum::<f64>() / n,
        duration: runs.iter().map(|c| c.duration).sum::<f64>() / n,
        e_each: runs.iter().map(|c| c.e).collect(),
        omega0,
        dt,
    }
}

/// Unclipped Kelvin-Voigt: `(e, omega0 * duration)`.
fn textbook(zeta: f64) -> (f64, f64) {
    let s = (1.0 - zeta * zeta).sqrt();
    ((-PI * zeta / s).exp(), PI / s)
}

/// Clipped Kelvin-Voigt (Schwager & Poeschel 2007): `(e, omega0 * duration)`.
fn clipped(zeta: f64) -> (f64, f64) {
    if zeta >= 1.0 {
        return ((-2.0f64).exp(), 4.0);
    }
    let s = (1.0 - zeta * zeta).sqrt();
    let phi_f = 2.0 * zeta.acos();
    ((-zeta * phi_f / s).exp(), phi_f / s + 2.0 * zeta)
}

/// Runs one setting at the default `t_c/50` and checks the phase-averaged restitution and
/// duration against `(e_a, omega0 T_a)` within 1%.
fn check(zeta: f64, limit: bool, analytic: (f64, f64)) {
    let a = averaged(zeta, limit, 50.0);
    assert!(a.e_each.iter().all(|&e| e > 0.0), "the grains must fly apart");
    let (ea, ta) = analytic;
    let e_err = a.e / ea - 1.0;
    let t_err = a.duration * a.omega0 / ta - 1.0;
    println!(
        "zeta {zeta} limit_damping {limit}: e = {:.6} (analytic {ea:.6}, rel err {e_err:+.3e}), \
         omega0 T = {:.6} (analytic {ta:.6}, rel err {t_err:+.3e})",
        a.e,
        a.duration * a.omega0
    );
    assert!(e_err.abs() < 0.01, "restitution off by {e_err:+.3e} (zeta {zeta}, limit_damping {limit})");
    assert!(t_err.abs() < 0.01, "duration off by {t_err:+.3e} (zeta {zeta}, limit_damping {limit})");
}

/// (a) `limit_damping = false`, `zeta = 0.1`: `e = exp(-pi zeta/sqrt(1-zeta^2))` and
/// `T = pi/omega_d`, within 1%.
#[test]
fn unclipped_zeta_0_1_matches_textbook_restitution_and_duration() {
    check(0.1, false, textbook(0.1));
}

/// (a) `limit_damping = false`, `zeta = 0.3`: `e = exp(-pi zeta/sqrt(1-zeta^2))` and
/// `T = pi/omega_d`, within 1%. Measured: `e` -1.97e-3, `T` +2.7e-4.
#[test]
fn unclipped_zeta_0_3_matches_textbook_restitution_and_duration() {
    check(0.3, false, textbook(0.3));
}

/// (a) `limit_damping = false`, `zeta = 0.7`: `e = exp(-pi zeta/sqrt(1-zeta^2)) = 0.0460` and
/// `T = pi/omega_d`, within 1%. Measured: `e` -4.3e-3, `T` +1.7e-3.
#[test]
fn unclipped_zeta_0_7_matches_textbook_restitution_and_duration() {
    check(0.7, false, textbook(0.7));
}

/// (b) clipped, `zeta = 0.1`: `e = exp(-2 zeta arccos(zeta)/s)`,
/// `T = (2 arccos(zeta)/s + 2 zeta)/omega0`, within 1%.
#[test]
fn clipped_zeta_0_1_matches_schwager_poeschel() {
    check(0.1, true, clipped(0.1));
}

/// (b) clipped, `zeta = 0.3`: `e = exp(-2 zeta arccos(zeta)/s)`,
/// `T = (2 arccos(zeta)/s + 2 zeta)/omega0`, within 1%.
#[test]
fn clipped_zeta_0_3_matches_schwager_poeschel() {
    check(0.3, true, clipped(0.3));
}

/// (b) clipped, `zeta = 0.7`: `e = exp(-2 zeta arccos(zeta)/s) = 0.2103`,
/// `T = (2 arccos(zeta)/s + 2 zeta)/omega0`, within 1%. Measured: `e` -3.6e-3, `T` +1.5e-3.
#[test]
fn clipped_zeta_0_7_matches_schwager_poeschel() {
    check(0.7, true, clipped(0.7));
}

/// (c) critical damping, clipped (the default contact law): the force vanishes at
/// `t_f = 2/omega0` with `x' = -v e^-2`, so the grains rebound with `e = exp(-2)` and the
/// contact lasts `4/omega0`; both within 1%. The criterion is this positive analytic `e`,
/// not "no rebound": the clipped critical oscillator always separates (the unclipped one
/// does not: `unclipped_critical_damping_never_rebounds`). Measured: `e` -4.9e-3, `T` +2.7e-3.
#[test]
fn clipped_critical_damping_rebounds_with_e_exp_minus_2() {
    check(1.0, true, clipped(1.0));
}

/// Clipped law: the per-collision restitution differs from the phase average by the
/// midpoint-rule error of the impulse of the onset jump `gn v`, `2 zeta omega0 dt (theta - 1/2)`
/// to first order, so the largest deviation over the phases sampled is
/// `2 zeta omega0 dt max|theta - 1/2|`. Checked within `2 omega0 dt` (relative) of that first-order
/// prediction: the next-order terms (spring impulse of the first step, change of the dashpot
/// force within the step) are `O(omega0 dt)` relative to it. Measured at `t_c/50`: 1.037x the
/// prediction at `zeta = 0.3`, 1.076x at `zeta = 1` (`2 omega0 dt = 0.126`). This is what makes
/// a per-collision 1% criterion impossible at `t_c/50` for `zeta > 0.16` with any fixed step,
/// and justifies averaging over entry phases.
#[test]
fn per_collision_spread_is_the_onset_jump() {
    let half_width = (0..PHASES).map(|k| ((k as f64 + 0.5) / PHASES as f64 - 0.5).abs()).fold(0.0, f64::max);
    for zeta in [0.3, 1.0] {
        let a = averaged(zeta, true, 50.0);
        let predicted = 2.0 * zeta * a.omega0 * a.dt * half_width;
        let dev = a.e_each.iter().map(|&e| (e / a.e - 1.0).abs()).fold(0.0, f64::max);
        let ratio = dev / predicted;
        println!(
            "zeta {zeta}: max per-collision deviation {dev:.4e}, first-order prediction {predicted:.4e}, ratio {ratio:.4}"
        );
        assert!(
            (ratio - 1.0).abs() < 2.0 * a.omega0 * a.dt,
            "zeta {zeta}: deviation {dev:.4e} vs first-order onset-jump prediction {predicted:.4e}"
        );
    }
}

/// Numbers in scientific notation, for messages.
fn sci(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:+.3e}")).collect::<Vec<_>>().join(", ")
}

/// (d) Order in `dt` of the unclipped `zeta = 0.3` restitution and duration at `t_c/50`,
/// `t_c/100`, `t_c/200`. Measured (phase-averaged): `e` errors -1.97e-3, -4.24e-4, -9.65e-5
/// (ratios 4.6, 4.4), duration errors +2.68e-4, +6.86e-5, +1.74e-5 (ratios 3.9, 4.0): second
/// order. Asserted: every halving divides the error by more than 3.
#[test]
fn restitution_error_is_second_order_in_dt() {
    let (ea, ta) = textbook(0.3);
    let mut e_err = Vec::new();
    let mut t_err = Vec::new();
    for spc in [50.0, 100.0, 200.0] {
        let a = averaged(0.3, false, spc);
        e_err.push(a.e / ea - 1.0);
        t_err.push(a.duration * a.omega0 / ta - 1.0);
    }
    println!("e errors {}, duration errors {}", sci(&e_err), sci(&t_err));
    for errs in [&e_err, &t_err] {
        for k in 0..2 {
            let ratio = errs[k] / errs[k + 1];
            println!("ratio {ratio:.3}");
            assert!(ratio > 3.0, "error ratio {ratio:.3} between dt and dt/2: {}", sci(errs));
        }
    }
}

/// The contact law itself, apart from the time integration: since the phase-averaged errors
/// are second order in `dt` (`restitution_error_is_second_order_in_dt`), the Richardson
/// extrapolation `(4 q(dt/2) - q(dt))/3` from `t_c/50` and `t_c/100` removes the `O(dt^2)`
/// term; it must match every analytic result of (a), (b), (c) within 1e-3.
#[test]
fn richardson_extrapolation_matches_every_analytic_result() {
    let mut settings: Vec<(f64, bool, (f64, f64))> = Vec::new();
    for zeta in [0.1, 0.3, 0.7] {
        settings.push((zeta, false, textbook(zeta)));
        settings.push((zeta, true, clipped(zeta)));
    }
    settings.push((1.0, true, clipped(1.0)));
    for (zeta, limit, (ea, ta)) in settings {
        let a = averaged(zeta, limit, 50.0);
        let b = averaged(zeta, limit, 100.0);
        let e = (4.0 * b.e - a.e) / 3.0;
        let t = (4.0 * b.duration - a.duration) / 3.0 * a.omega0;
        let (e_err, t_err) = (e / ea - 1.0, t / ta - 1.0);
        println!("zeta {zeta} limit_damping {limit}: extrapolated e rel err {e_err:+.3e}, T rel err {t_err:+.3e}");
        assert!(e_err.abs() < 1e-3, "zeta {zeta} limit {limit}: extrapolated e off by {e_err:+.3e}");
        assert!(t_err.abs() < 1e-3, "zeta {zeta} limit {limit}: extrapolated T off by {t_err:+.3e}");
    }
}

/// (c) critical damping without the clip (`limit_damping = false`): `x = v t exp(-omega0 t)`
/// never returns to zero, so the grains never separate: no rebound. Checked over 20 contact
/// times: the overlap stays positive after the first touch and the relative velocity decays
/// below `1e-6 v` (analytically `v (omega0 t - 1) exp(-omega0 t)`, about `e^-60` by then).
#[test]
fn unclipped_critical_damping_never_rebounds() {
    let s = scene(1.0, false, 50.0);
    let dt = common::dt_of(&s);
    let recs = [
        common::mobile(0, 20.0, 5.0, R, 0.5 * V, 0.0, 0.0),
        common::mobile(1, 20.0 + 2.0 * R + 3.5 * V * dt, 5.0, R, -0.5 * V, 0.0, 0.0),
    ];
    let mut w = common::world::<Frictionless>(&s, &recs);
    let t_c = PI / (s.contact.kn / (0.5 * common::disk_mass(1.0, R))).sqrt();
    let mut touched = false;
    for _ in 0..(20.0 * t_c / dt) as u64 {
        w.step();
        let (a, b) = (common::row(&w, 0), common::row(&w, 1));
        let overlap = 2.0 * R - (w.grains().x[b] - w.grains().x[a]);
        touched |= overlap > 0.0;
        assert!(!touched || overlap > 0.0, "the grains separated: a rebound");
    }
    let (a, b) = (common::row(&w, 0), common::row(&w, 1));
    let dv = (w.grains().vx[b] - w.grains().vx[a]).abs();
    assert!(touched && dv < 1e-6 * V, "relative velocity {dv:e} after 20 contact times");
}
