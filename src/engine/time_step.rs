//! The time step: chosen once per run from the contact stiffnesses and the lightest pair,
//! refused above the stability limit of the stiffest damped mode (SPEC section 3). The one
//! home of `dt`: the world's [`crate::engine::world::Dynamics`] holds the chosen
//! [`TimeStep`], and every phase of a step reads it from there.

use std::f64::consts::PI;
use std::fmt;

/// What the time step is derived from: the contact law's stiffnesses and damping, and the
/// effective mass of the lightest pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeInputs {
    /// Normal stiffness `kn` (force per length).
    pub kn: f64,
    /// Tangential stiffness `kt` (force per length).
    pub kt: f64,
    /// Coulomb coefficient `mu`; the tangential mode exists only when `mu > 0` and `kt > 0`.
    pub mu: f64,
    /// Normal damping ratio `zeta`.
    pub zeta: f64,
    /// Tangential dashpot `g_t` (force per velocity).
    pub gt: f64,
    /// Effective mass `m_eff = m_min / 2` of the two lightest grains.
    pub m_eff: f64,
}

/// How the step was asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepRequest {
    /// `dt = t_c / steps_per_contact` of the stiffest mode.
    Automatic {
        /// Steps per undamped contact duration.
        steps_per_contact: f64,
    },
    /// An explicit `dt`.
    Given(f64),
}

/// The time step a run uses, with the mode that set it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStep {
    /// The step used.
    pub dt: f64,
    /// Undamped contact duration `t_c = pi / omega` of the stiffest mode.
    pub t_c: f64,
    /// Stability limit of one pair, the smallest over its modes of
    /// [`damped_step_limit`]`(omega^2, 2 zeta omega)` `= 2 (sqrt(1 + 4 zeta^2) - 2 zeta) / omega`.
    pub limit: f64,
    /// Which mode is the stiffest.
    pub mode: &'static str,
    /// How it was asked for.
    pub request: StepRequest,
}

/// A time step at or above the stability limit.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("dt = {dt:.6e} is above the stability limit {limit:.6e} set by the damped {mode} mode")]
pub struct UnstableStep {
    /// The step asked for.
    pub dt: f64,
    /// The limit it violates.
    pub limit: f64,
    /// The mode that sets the limit.
    pub mode: &'static str,
}

impl TimeStep {
    /// The step asked for by `request`, refused at or above the stability limit.
    ///
    /// Normal mode: `omega_n^2 = kn / m_eff`, damping ratio `zeta`.
    /// Tangential-rotational mode of a sticking disk pair (`I = m r^2/2`):
    /// `omega_t^2 = 3 kt / m_eff`, damping ratio `gt / (2 sqrt(kt m_eff / 3))`.
    pub fn choose(m: &ModeInputs, request: StepRequest) -> Result<TimeStep, UnstableStep> {
        let mut modes = vec![("normal", (m.kn / m.m_eff).sqrt(), m.zeta)];
        if m.mu > 0.0 && m.kt > 0.0 {
            let omega_t = (3.0 * m.kt / m.m_eff).sqrt();
            let zeta_t = m.gt / (2.0 * (m.kt * m.m_eff / 3.0).sqrt());
            modes.push(("tangential-rotational", omega_t, zeta_t));
        }
        let (mode, omega, _) = modes.iter().cloned().fold(modes[0], |a, b| if b.1 > a.1 { b } else { a });
        let (limit, limit_mode) = modes
            .iter()
            .map(|&(name, w, z)| (damped_step_limit(w * w, 2.0 * z * w), name))
            .fold((f64::INFINITY, ""), |a, b| if b.0 < a.0 { b } else { a });
        let t_c = PI / omega;
        let dt = match request {
            StepRequest::Given(dt) => dt,
            StepRequest::Automatic { steps_per_contact } => t_c / steps_per_contact,
        };
        if dt.is_nan() || dt >= limit {
            return Err(UnstableStep { dt, limit, mode: limit_mode });
        }
        Ok(TimeStep { dt, t_c, limit, mode, request })
    }

    /// This step times `q`, with the same mode and pair limit (a coarser step a run takes
    /// after checking it against its network, [`crate::engine::network_modes`]).
    pub fn scaled(&self, q: f64) -> TimeStep {
        let request = match self.request {
            StepRequest::Given(dt) => StepRequest::Given(dt * q),
            StepRequest::Automatic { steps_per_contact } => {
                StepRequest::Automatic { steps_per_contact: steps_per_contact / q }
            }
        };
        TimeStep { dt: self.dt * q, request, ..*self }
    }
}

impl fmt::Display for TimeStep {
    /// Why this `dt`: `automatic t_c/50 of the tangential-rotational mode`, or
    /// `given in the scene (t_c/25.0)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.request {
            StepRequest::Given(dt) => write!(f, "given in the scene (t_c/{:.1})", self.t_c / dt),
            StepRequest::Automatic { steps_per_contact } => {
                write!(f, "automatic t_c/{steps_per_contact} of the {} mode", self.mode)
            }
        }
    }
}

/// The largest stable time step of a damped mode `u'' + c u' + k u = 0` (`k = omega^2` in
/// 1/time^2, `c = 2 zeta omega` in 1/time) under this integrator (velocity Verlet whose
/// dashpot sees the predicted velocity `v(n+1/2) + dt/2 a(n)`, [`crate::engine::integrate`]):
/// `dt_max = 2 / (c + sqrt(c^2 + k))`, i.e. `k dt^2 + 4 c dt < 4`.
///
/// One step maps `(x, v, a)` linearly; with `W = omega dt`, `Z = zeta` its characteristic
/// polynomial is `l^3 + (W^2 + 3 W Z - 2) l^2 + (1 - 4 W Z) l + W Z`, and of Jury's conditions
/// for its roots to lie inside the unit circle the one that binds is `-P(-1) = 4 - W^2 - 8 W Z
/// > 0`. At `zeta = 1` the limit is `omega dt = 0.472` (`t_c/6.65`), at `zeta = 0` it is the
/// undamped `omega dt = 2`. Infinite for a mode with neither stiffness nor damping.
pub fn damped_step_limit(k: f64, c: f64) -> f64 {
    2.0 / (c + (c * c + k).sqrt())
}
