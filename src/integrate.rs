//! Velocity Verlet for translation and rotation, and the choice of the time step.
//!
//! One step: `v += dt/2 f/m` (and `w += dt/2 tau/I`), `x += dt v` (x wrapped into `[0, W)`),
//! forces at the new positions, `v += dt/2 f/m`. The tangential spring advances with the
//! half-step (midpoint) velocity; the dashpots see the full-step velocity predicted as
//! `v(n+1/2) + dt/2 a(n)`. With the half-step velocity alone (LAMMPS' `fix nve/sphere`) the
//! dashpot lags by `dt/2` and the damped part is first order in `dt`; with the prediction
//! it is second order (measured in `tests/collision.rs`).

use crate::contact::{Friction, PackedGrain};
use crate::force::{Accum, CHUNKS};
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

/// Per-grain columns derived for the force evaluation of a step, re-ordered with the grains.
#[derive(Clone, Debug, Default)]
pub struct Derived {
    /// What the force kernels read of each grain (written by the integrator every step).
    pub pack: Vec<PackedGrain>,
    /// Weight `m g` of a mobile grain, 0 for a fixed one (force units).
    pub weight: Vec<f64>,
}

impl Derived {
    /// Columns for the grains of `g` under gravity `gravity`.
    pub fn of(g: &Grains, gravity: f64) -> Derived {
        let mut d = Derived { pack: vec![PackedGrain::default(); g.len()], weight: Vec::new() };
        d.set_weights(g, gravity);
        d
    }

    /// `weight = g / inv_mass` (0 for a fixed grain).
    pub fn set_weights(&mut self, g: &Grains, gravity: f64) {
        self.weight.clear();
        self.weight.extend(g.inv_mass.iter().map(|&im| if im > 0.0 { gravity / im } else { 0.0 }));
    }

    /// Re-packs every record from the grains in the middle of a step (after a re-sort),
    /// exactly as the integrator packed them: `v(n+1/2)` plus `h a(n)`.
    pub fn repack<F: Friction>(&mut self, g: &Grains, h: f64) {
        for (k, p) in self.pack.iter_mut().enumerate() {
            let im = g.inv_mass[k];
            let alpha = if F::ON { h * g.torque[k] * g.inv_inertia[k] } else { 0.0 };
            let omega = if F::ON { g.omega[k] } else { 0.0 };
            *p = PackedGrain::new(
                g.x[k],
                g.y[k],
                g.vx[k],
                g.vy[k],
                omega,
                g.r[k],
                h * g.fx[k] * im,
                h * g.fy[k] * im,
                alpha,
            );
        }
    }
}

/// The per-grain columns one integration part reads and writes, cut to its rows.
pub struct Rows<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub vx: &'a mut [f64],
    pub vy: &'a mut [f64],
    pub omega: &'a mut [f64],
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub torque: &'a mut [f64],
    pub pack: &'a mut [PackedGrain],
    /// The chunks' force buffers (summed in chunk order, then cleared).
    pub acc: [&'a mut [Accum]; CHUNKS],
    pub r: &'a [f64],
    pub inv_mass: &'a [f64],
    pub inv_inertia: &'a [f64],
    pub ext_fx: &'a [f64],
    pub ext_fy: &'a [f64],
    pub weight: &'a [f64],
    pub x_build: &'a [f64],
    pub y_build: &'a [f64],
}

/// What a step's integration does to each grain of `rows`, in this order:
/// - `CLOSE` (end of the previous step): total force `f = sum_c buf_c + f_ext - (0, m g)`
///   (chunk buffers cleared), then the half kick `v += h f/m`, `w += h tau/I`;
/// - `OPEN` (start of the next step): half kick `v += h f/m`, drift `x += dt v` (x wrapped
///   into `[0, W)`), and the kernels' record of the grain ([`PackedGrain`]: the dashpots
///   see `v + h f/m`, `w + h tau/I`).
///
/// Returns the largest squared displacement since the last neighbour build (minimum image
/// in x), 0 without `OPEN`. `h = dt/2`.
pub fn integrate_rows<F: Friction, const CLOSE: bool, const OPEN: bool>(r: Rows, h: f64, dt: f64, width: f64) -> f64 {
    let n = r.x.len();
    // Equal lengths let the compiler drop the bounds checks in the loop.
    let cols = [&*r.y, &*r.vx, &*r.vy, &*r.omega, &*r.fx, &*r.fy, &*r.torque];
    let inputs = [r.r, r.inv_mass, r.inv_inertia, r.ext_fx, r.ext_fy, r.weight, r.x_build, r.y_build];
    let bufs = r.acc.iter().map(|b| b.len());
    assert!(
        cols.iter().chain(&inputs).map(|c| c.len()).chain(bufs).chain([r.pack.len()]).all(|l| l == n),
        "integration columns differ in length"
    );
    let mut max_sq = 0.0f64;
    for k in 0..n {
        let im = r.inv_mass[k];
        if CLOSE {
            let (mut fx, mut fy, mut tq) = (0.0, 0.0, 0.0);
            for c in 0..CHUNKS {
                let a = std::mem::take(&mut r.acc[c][k]).0;
                fx += a[0];
                fy += a[1];
                if F::ON {
                    tq += a[2];
                }
            }
            fx += r.ext_fx[k];
            fy += r.ext_fy[k] - r.weight[k];
            r.fx[k] = fx;
            r.fy[k] = fy;
            r.vx[k] += h * fx * im;
            r.vy[k] += h * fy * im;
            if F::ON {
                r.torque[k] = tq;
                r.omega[k] += h * tq * r.inv_inertia[k];
            }
        }
        if OPEN {
            let (ax, ay) = (h * r.fx[k] * im, h * r.fy[k] * im);
            r.vx[k] += ax;
            r.vy[k] += ay;
            let (mut omega, mut alpha) = (0.0, 0.0);
            if F::ON {
                alpha = h * r.torque[k] * r.inv_inertia[k];
                r.omega[k] += alpha;
                omega = r.omega[k];
            }
            let mut x = r.x[k] + dt * r.vx[k];
            if x >= width {
                x -= width;
            } else if x < 0.0 {
                x += width;
            }
            r.x[k] = x;
            r.y[k] += dt * r.vy[k];
            r.pack[k] = PackedGrain::new(x, r.y[k], r.vx[k], r.vy[k], omega, r.r[k], ax, ay, alpha);
            let dx = crate::neighbors::wrap_delta(x - r.x_build[k], width);
            let dy = r.y[k] - r.y_build[k];
            // A plain comparison, not `f64::max`: no NaN handling in the loop-carried chain (a
            // NaN position is caught by the run's blow-up test).
            let d2 = dx * dx + dy * dy;
            if d2 > max_sq {
                max_sq = d2;
            }
        }
    }
    max_sq
}
