//! Velocity Verlet for translation and rotation, and the choice of the time step.
//!
//! One step: `v += dt/2 f/m` (and `w += dt/2 tau/I`), `x += dt v` (x wrapped into `[0, W)`),
//! forces at the new positions, `v += dt/2 f/m`. The tangential spring advances with the
//! half-step (midpoint) velocity; the dashpots see the full-step velocity predicted as
//! `v(n+1/2) + dt/2 a(n)`. With the half-step velocity alone (LAMMPS' `fix nve/sphere`) the
//! dashpot lags by `dt/2` and the damped part is first order in `dt`; with the prediction
//! it is second order (measured in `tests/collision.rs`).

use crate::contact::Friction;
use crate::grains::Grains;
use crate::scene::{Scene, SceneError};
use std::f64::consts::PI;

/// The time step a run uses, with the mode that set it.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStep {
    /// The step used.
    pub dt: f64,
    /// Undamped contact duration `t_c = pi / omega` of the stiffest mode.
    pub t_c: f64,
    /// Stability limit, the smallest over the modes of `2 (sqrt(1 + zeta^2) - zeta) / omega`.
    pub limit: f64,
    /// Which mode is the stiffest.
    pub mode: &'static str,
    /// Why this dt: automatic or given.
    pub reason: String,
}

impl TimeStep {
    /// Automatic `dt = t_c / steps_per_contact` for the two lightest grains, or the scene's
    /// explicit `dt`, refused above the stability limit of the stiffest mode.
    ///
    /// Normal mode: `omega_n^2 = kn / m_eff`, damping ratio `zeta`.
    /// Tangential-rotational mode of a sticking disk pair (`I = m r^2/2`):
    /// `omega_t^2 = 3 kt / m_eff`, damping ratio `gt / (2 sqrt(kt m_eff / 3))`.
    /// `m_eff = m_min / 2`, `m_min = rho pi Rmin^2`.
    pub fn choose(scene: &Scene) -> Result<TimeStep, SceneError> {
        let c = &scene.contact;
        let m_eff = 0.5 * scene.grains.density * PI * scene.grains.r_min.powi(2);
        let mut modes = vec![("normal", (c.kn / m_eff).sqrt(), c.zeta)];
        if c.mu > 0.0 && c.kt > 0.0 {
            let omega_t = (3.0 * c.kt / m_eff).sqrt();
            let zeta_t = c.gt / (2.0 * (c.kt * m_eff / 3.0).sqrt());
            modes.push(("tangential-rotational", omega_t, zeta_t));
        }
        let (mode, omega, _) = modes.iter().cloned().fold(modes[0], |a, b| if b.1 > a.1 { b } else { a });
        let (limit, limit_mode) = modes
            .iter()
            .map(|&(name, w, z)| (2.0 * ((1.0 + z * z).sqrt() - z) / w, name))
            .fold((f64::INFINITY, ""), |a, b| if b.0 < a.0 { b } else { a });
        let t_c = PI / omega;
        let n = &scene.numerics;
        let (dt, reason) = if n.dt > 0.0 {
            (n.dt, format!("given in the scene (t_c/{:.1})", t_c / n.dt))
        } else {
            (t_c / n.steps_per_contact, format!("automatic t_c/{} of the {mode} mode", n.steps_per_contact))
        };
        if dt.is_nan() || dt >= limit {
            return Err(SceneError {
                key: if n.dt > 0.0 { "numerics.dt".into() } else { "numerics.steps_per_contact".into() },
                reason: format!(
                    "dt = {dt:.6e} is above the stability limit {limit:.6e} set by the damped {limit_mode} mode"
                ),
            });
        }
        Ok(TimeStep { dt, t_c, limit, mode, reason })
    }
}

/// Half kick `v += h f/m`, and `w += h tau/I` when rotations are active.
pub fn kick<F: Friction>(g: &mut Grains, h: f64) {
    for k in 0..g.len() {
        let im = g.inv_mass[k];
        g.vx[k] += h * g.fx[k] * im;
        g.vy[k] += h * g.fy[k] * im;
    }
    if F::ON {
        for k in 0..g.len() {
            g.omega[k] += h * g.torque[k] * g.inv_inertia[k];
        }
    }
}

/// Drift `x += dt v` with x wrapped into `[0, W)`; returns the largest squared displacement
/// since the last neighbour build (minimum image in x).
pub fn drift(g: &mut Grains, dt: f64, width: f64) -> f64 {
    let mut max_sq = 0.0f64;
    for k in 0..g.len() {
        let mut x = g.x[k] + dt * g.vx[k];
        if x >= width {
            x -= width;
        } else if x < 0.0 {
            x += width;
        }
        g.x[k] = x;
        g.y[k] += dt * g.vy[k];
        let dx = crate::neighbors::wrap_delta(x - g.x_build[k], width);
        let dy = g.y[k] - g.y_build[k];
        max_sq = max_sq.max(dx * dx + dy * dy);
    }
    max_sq
}
