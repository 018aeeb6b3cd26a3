//! The contact law of SPEC section 2 as the scalar reference, in the form the kernels use.
//!
//! Per pair `i-j` (`n` the unit normal from `j` to `i`, `t = (-n_y, n_x)`):
//! - overlap `delta = r_i + r_j - |x_i - x_j|`, normal velocity `v_n = (v_i - v_j) . n`
//!   (dashpots see the predicted full-step velocities, the spring increment the half-step ones);
//! - `f_n = kn delta - g_n v_n`, `g_n = 2 zeta sqrt(m_eff kn)`, `m_eff = 1/(1/m_i + 1/m_j)`,
//!   clipped at `f_n >= 0` when `limit_damping`;
//! - tangential velocity at the contact `v_t = (v_i - v_j) . t - (r_i w_i + r_j w_j)`;
//!   elastic displacement `s += v_t dt` (a scalar along `t`: in 2D, carrying it along the
//!   rotating contact frame is exactly "kept tangent to the contact plane");
//! - `f_t = -kt s - g_t v_t`, and if `|f_t| > mu f_n` the contact slides: `f_t = +-mu f_n`,
//!   `s = -(f_t + g_t v_t)/kt`;
//! - force on `i`: `f_n n + f_t t` (opposite on `j`); torque on each: `-r f_t`.
//!   `s` is symmetric in `i <-> j` (both `n` and `t` flip), so no sign follows a re-ordering.
//!
//! Owns the law's constants and its scalar evaluation; knows nothing of lists or storage.

use crate::engine::contact::friction::Friction;
use crate::engine::grains::Grains;
use crate::engine::neighbors::wrap_delta;

/// Contact-law constants in the form the kernels use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Normal stiffness `kn` (force per length).
    pub kn: f64,
    /// Tangential stiffness `kt` (force per length).
    pub kt: f64,
    /// Coulomb friction coefficient `mu`.
    pub mu: f64,
    /// `2 zeta sqrt(kn)`: `g_n = two_zeta_sqrt_kn * sqrt(m_eff)`.
    pub two_zeta_sqrt_kn: f64,
    /// Tangential dashpot `g_t` (force per velocity).
    pub gt: f64,
    /// Clip `f_n >= 0` (no cohesion).
    pub limit_damping: bool,
}

/// Result of the law for one touching pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// Unit normal from j to i.
    pub nx: f64,
    /// y component of the unit normal from j to i.
    pub ny: f64,
    /// Overlap `delta > 0`.
    pub delta: f64,
    /// Normal force magnitude (compression positive).
    pub f_n: f64,
    /// Tangential force along `t = (-n_y, n_x)` on grain i.
    pub ft: f64,
    /// At the Coulomb limit.
    pub sliding: bool,
}

impl PairForce {
    /// The force on grain `i`, `f_n n + f_t t` with `t = (-n_y, n_x)`: `(F_x, F_y)` (force
    /// units); grain `j` receives its opposite.
    pub fn on_i(&self) -> (f64, f64) {
        (self.f_n * self.nx - self.ft * self.ny, self.f_n * self.ny + self.ft * self.nx)
    }
}

/// Relative kinematics of a pair, everything the law reads.
#[derive(Clone, Copy, Debug)]
pub struct PairKinematics {
    /// Separation `x_i - x_j` (minimum image in x, length units).
    pub dx: f64,
    /// Separation `y_i - y_j` (length units).
    pub dy: f64,
    /// Relative velocity that advances the tangential spring (the half-step velocity in the
    /// integrator: the midpoint of the step, so `s` is second order).
    pub dvx: f64,
    /// y component of that relative velocity, `vy_i - vy_j`.
    pub dvy: f64,
    /// `u_i + u_j = r_i w_i + r_j w_j` with the same velocities.
    pub spin: f64,
    /// Relative velocity seen by the dashpots: the full-step velocity predicted as
    /// `v(n+1/2) + dt/2 a(n)`, which keeps the damped part second order in `dt`.
    pub dvx_damp: f64,
    /// y component of the relative velocity the dashpots see.
    pub dvy_damp: f64,
    /// Rim-speed sum `r_i w_i + r_j w_j` the tangential dashpot sees, with the predicted velocities.
    pub spin_damp: f64,
    /// Radius `r_i` of grain i (length units).
    pub ri: f64,
    /// Radius `r_j` of grain j (length units).
    pub rj: f64,
    /// `r_i + r_j`.
    pub rs: f64,
    /// Normal dashpot coefficient of the pair, [`normal_damping`].
    pub gn: f64,
}

/// What the force kernels read of one grain, packed into one cache line and written by the
/// integrator every step: position, half-step velocity, rim speed `u = r w`, and the
/// velocities the dashpots see, predicted as `v(n+1/2) + dt/2 a(n)` (`u_damp` likewise).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct PackedGrain {
    /// `[x, y, vx, vy, u, vx_damp, vy_damp, u_damp]`.
    pub v: [f64; 8],
}

impl PackedGrain {
    /// The record of a grain; `(ax, ay, alpha)` is the velocity change `dt/2 a(n)` the
    /// dashpots anticipate (0 for a state at the end of a step).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn new(x: f64, y: f64, vx: f64, vy: f64, omega: f64, r: f64, ax: f64, ay: f64, alpha: f64) -> PackedGrain {
        PackedGrain { v: [x, y, vx, vy, r * omega, vx + ax, vy + ay, r * (omega + alpha)] }
    }

    /// Row `k` of `g` at the end of a step (the dashpots see the current velocities).
    #[inline(always)]
    pub fn current(g: &Grains, k: usize) -> PackedGrain {
        PackedGrain::new(g.x[k], g.y[k], g.vx[k], g.vy[k], g.omega[k], g.r[k], 0.0, 0.0, 0.0)
    }
}

/// Normal dashpot coefficient `g_n = 2 zeta sqrt(kn m_eff) = 2 zeta sqrt(kn) / sqrt(1/m_i + 1/m_j)`
/// (mass/time), from `inv_mass_sum = 1/m_i + 1/m_j`.
#[inline(always)]
pub fn normal_damping(law: &ContactLaw, inv_mass_sum: f64) -> f64 {
    law.two_zeta_sqrt_kn / inv_mass_sum.sqrt()
}

impl PairKinematics {
    /// Kinematics of the pair of records `a = i, b = j` (minimum image in x), radii
    /// `ri, rj`, dashpot coefficient `gn`.
    #[inline(always)]
    pub fn of(a: &PackedGrain, b: &PackedGrain, ri: f64, rj: f64, width: f64, gn: f64) -> PairKinematics {
        let (a, b) = (&a.v, &b.v);
        PairKinematics {
            dx: wrap_delta(a[0] - b[0], width),
            dy: a[1] - b[1],
            dvx: a[2] - b[2],
            dvy: a[3] - b[3],
            spin: a[4] + b[4],
            dvx_damp: a[5] - b[5],
            dvy_damp: a[6] - b[6],
            spin_damp: a[7] + b[7],
            ri,
            rj,
            rs: ri + rj,
            gn,
        }
    }
}

impl ContactLaw {
    /// The scalar reference law over a step `dt`. `s` is the pair's tangential displacement:
    /// advanced by `v_t dt` and cut at the Coulomb limit when `F::ON`, zeroed when the pair is apart.
    /// Returns `None` for a pair that does not touch. The SIMD kernel ([`crate::engine::force::kernel`])
    /// performs exactly these operations in the same order, lane by lane.
    #[inline(always)]
    pub fn apply<F: Friction>(&self, k: &PairKinematics, dt: f64, s: &mut f64) -> Option<PairForce> {
        let d2 = k.dx * k.dx + k.dy * k.dy;
        let rs = k.rs;
        if d2 >= rs * rs {
            *s = 0.0;
            return None;
        }
        let d = d2.sqrt();
        let inv_d = 1.0 / d;
        let (nx, ny) = (k.dx * inv_d, k.dy * inv_d);
        let delta = rs - d;
        let vn = k.dvx_damp * nx + k.dvy_damp * ny;
        let mut f_n = self.kn * delta - k.gn * vn;
        if self.limit_damping && f_n < 0.0 {
            f_n = 0.0;
        }
        let (mut ft, mut sliding) = (0.0, false);
        if F::ON {
            let vt = -k.dvx * ny + k.dvy * nx - k.spin;
            let vt_damp = -k.dvx_damp * ny + k.dvy_damp * nx - k.spin_damp;
            *s += vt * dt;
            ft = -self.kt * *s - self.gt * vt_damp;
            let limit = self.mu * if f_n < 0.0 { 0.0 } else { f_n };
            if ft.abs() > limit {
                ft = if ft < 0.0 { -limit } else { limit };
                *s = -(ft + self.gt * vt_damp) / self.kt;
                sliding = true;
            }
        }
        Some(PairForce { nx, ny, delta, f_n, ft, sliding })
    }
}
