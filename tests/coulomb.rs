//! Coulomb friction threshold: a grain pressed on a (nearly) flat fixed floor by a constant
//! normal load, then pushed sideways at its centre by a slowly growing force.
//!
//! Geometry and why. A horizontal force at the centre of a free disk also makes it roll
//! (on one contact, rotational balance about the centre forces `f_t = 0`, so a free disk
//! has no static state under a sideways push), so the grain's rotation is frozen
//! (`inv_inertia = 0`: infinite moment of inertia). The floor is one fixed grain of radius
//! `R_F = 1000` right below (flat to `u/R_F ~ 1e-6` over the elastic displacement `u`).
//! Gravity is 0; the load `P` is an external force straight down the line of centres, and
//! the grain starts at the static overlap `P/kn`. Then the only tangential load is the push
//! `F(t)`, and the analytic statics is: the contact force is `(-F, P)`, sticking while
//! `F <= mu P`, sliding at `F = mu P` (corrections from the tilt of the normal:
//! `u/(R_F + r) < 1e-6` relative).
//!
//! Dynamics of the quasi-static ramp `F = rho t` (analytic, undamped tangential spring,
//! `gt = 0`): while sticking, the grain is a mass `m` on the spring `kt`, so
//! `u(t) = (rho/kt) (t - sin(omega_t t)/omega_t)`, `omega_t = sqrt(kt/m)`: the tangential
//! force `kt u` lags the push by `(rho/omega_t) sin(omega_t t)`, at most `rho/omega_t`, and
//! slip starts when `F(t)` is within `rho/omega_t` of `mu P`. `rho` is chosen so that
//! `rho/omega_t = 1e-3 mu P`.
mod common;

use granresp::engine::{Contact, Frictional, Grains, World};
use granresp::scene::Scene;

/// Mobile grain radius.
const R: f64 = 0.5;
/// Floor radius.
const R_F: f64 = 1000.0;
/// Normal load.
const P: f64 = 1.0;
/// Floor centre x (the world is wide enough that no periodic image matters).
const X0: f64 = 2000.0;

/// The contact of the mobile grain (tag 0), and the force it exerts on that grain.
fn contact_on_mobile(w: &World<Frictional>) -> Option<(Contact, f64, f64)> {
    let me = common::row(w, 0);
    let c = w.contacts().into_iter().find(|c| c.i == me || c.j == me)?;
    let f = &c.force;
    let (tx, ty) = (-f.ny, f.nx);
    let (fx, fy) = (f.f_n * f.nx + f.ft * tx, f.f_n * f.ny + f.ft * ty);
    let sign = if c.i == me { 1.0 } else { -1.0 };
    Some((c, sign * fx, sign * fy))
}

/// What one ramp measured.
struct Ramp {
    mu: f64,
    kt: f64,
    /// `rho/omega_t`.
    lag: f64,
    /// `rho dt`: the push is held constant over each step.
    increment: f64,
    worst_lag: f64,
    worst_u: f64,
    worst_fy: f64,
    f_slip: f64,
    sliding_steps: u64,
    /// Largest `| |ft|/(mu fn) - 1 |` while sliding, `fn` the kernel's (as `contacts()` reports it).
    worst_coulomb: f64,
}

/// Runs the ramp up to `F = 1.2 mu P`, checking at every step that the contact exists, sticks
/// while `F <= 0.9 mu P` (with `|f_t| <= mu f_n`), and slides from `F = mu P + 2 rho/omega_t`.
fn ramp() -> Ramp {
    let mut scene = Scene::default();
    scene.gravity.g = 0.0;
    scene.layer.width = 2.0 * X0;
    let (mu, kn, kt) = (scene.contact.mu, scene.contact.kn, scene.contact.kt);
    let delta0 = P / kn;
    let recs = [common::mobile(0, X0, R - delta0, R, 0.0, 0.0, 0.0), common::fixed(1, X0, -R_F, R_F)];
    // The block cannot rotate: its inverse inertia is zero.
    let mut grains = Grains::from_records(&recs, scene.grains.density);
    grains.inv_inertia[0] = 0.0;
    let mut w: World<Frictional> = common::world_of(&scene, grains);
    w.set_external_force(0, 0.0, -P);
    // World::new evaluated the forces before the load was set: the first half kick must see it.
    w.evaluate_forces();
    let m = common::disk_mass(scene.grains.density, R);
    let omega_t = (kt / m).sqrt();
    let lag = 1e-3 * mu * P;
    let rho = lag * omega_t;
    let dt = w.dt();
    println!("dt {dt:.3e}, omega_t dt {:.3e}, rho {rho:.4e}, lag rho/omega_t {lag:.3e}", omega_t * dt);
    let mut out = Ramp {
        mu,
        kt,
        lag,
        increment: rho * dt,
        worst_lag: 0.0,
        worst_u: 0.0,
        worst_fy: 0.0,
        f_slip: f64::NAN,
        sliding_steps: 0,
        worst_coulomb: 0.0,
    };
    let mut n = 0u64;
    loop {
        n += 1;
        let f_push = rho * n as f64 * dt;
        w.set_external_force(0, f_push, -P);
        w.step();
        if f_push > 1.2 * mu * P {
            break;
        }
        let me = common::row(&w, 0);
        let (c, fx, fy) = contact_on_mobile(&w).expect("the grain stays on the floor");
        assert!(w.grains().omega[me] == 0.0, "rotation is frozen");
        if c.force.sliding && out.f_slip.is_nan() {
            out.f_slip = f_push;
        }
        if f_push <= 0.9 * mu * P {
            assert!(!c.force.sliding, "slides at F = {:.4} mu P", f_push / (mu * P));
            assert!(c.force.ft.abs() <= mu * c.force.f_n, "|ft| above mu fn while sticking");
            let u = w.grains().x[me] - X0;
            out.worst_u = out.worst_u.max((u - f_push / kt).abs());
            out.worst_lag = out.worst_lag.max((fx + f_push).abs());
            out.worst_fy = out.worst_fy.max((fy - P).abs());
        }
        if f_push >= mu * P + 2.0 * lag {
            assert!(c.force.sliding, "sticks at F = {:.6} mu P", f_push / (mu * P));
            out.sliding_steps += 1;
            out.worst_coulomb = out.worst_coulomb.max((c.force.ft.abs() / (mu * c.force.f_n) - 1.0).abs());
        }
    }
    println!(
        "sticking: max |fx + F| = {:.4e} (bound {:.4e}), max |u - F/kt| = {:.4e} (bound {:.4e}), max |fy - P| = {:.3e}",
        out.worst_lag,
        lag + out.increment,
        out.worst_u,
        (lag + out.increment) / kt,
        out.worst_fy
    );
    println!(
        "first slip at F/(mu P) = {:.7} (analytic 1 +- {:.2e})",
        out.f_slip / (mu * P),
        (lag + out.increment) / (mu * P)
    );
    println!(
        "sliding over {} steps: max | |ft|/(mu fn) - 1 | = {:.3e} (World::contacts reports the kernel's fn)",
        out.sliding_steps, out.worst_coulomb
    );
    out
}

/// Sticks below the threshold, slips at `F = mu P` within the analytic lag, and slides at the
/// Coulomb limit, with the default contact law (`mu = 0.5`, `kt = 750`, `zeta = 1`):
/// - while `F <= 0.9 mu P`: the contact never slides, `|f_t| <= mu f_n`, the contact force
///   balances the load, `|f_x + F| <= rho/omega_t + rho dt` (the analytic lag, plus one ramp
///   increment since the push is held constant over each step; Verlet's amplitude error
///   `O((omega_t dt)^2) = 3e-4` relative is inside that), `|f_y - P| <= 1e-6 P` (tilt of the
///   normal `< 1e-6`), and the displacement is the elastic one, `|u - F/kt| <= (rho/omega_t +
///   rho dt)/kt`;
/// - the first sliding step has `|F/(mu P) - 1| <= (rho/omega_t + rho dt)/(mu P) + 1e-6`;
/// - from `F = mu P + 2 rho/omega_t` on, the contact slides at every step with
///   `|f_t| = mu f_n` to 1e-9 relative, `f_n` being the normal force the kernel used.
#[test]
fn stick_below_and_slide_at_mu_fn() {
    let r = ramp();
    let bound = r.lag + r.increment;
    assert!(r.worst_lag <= bound, "tangential force lags the push by {:.4e}", r.worst_lag);
    assert!(r.worst_u <= bound / r.kt, "displacement off the elastic one by {:.4e}", r.worst_u);
    assert!(r.worst_fy <= 1e-6 * P, "normal force off the load by {:.3e}", r.worst_fy);
    let slip = r.f_slip / (r.mu * P);
    assert!((slip - 1.0).abs() <= bound / (r.mu * P) + 1e-6, "slip at F = {slip:.7} mu P");
    assert!(r.sliding_steps > 1000, "too short a sliding phase");
    assert!(r.worst_coulomb <= 1e-9, "sliding |ft| differs from mu fn by {:.3e}", r.worst_coulomb);
}
