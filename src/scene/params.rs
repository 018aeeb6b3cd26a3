//! Typed parameters: a validated scene with what it determines for the engine, computed once.

use crate::engine::{ContactLaw, Dynamics, ModeInputs, StepRequest, TimeStep};
use crate::scene::{Scene, SceneError};
use std::f64::consts::PI;

/// A validated scene and the dynamics it determines, with the time step chosen once.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The scene as read (the file format; kept for checkpoints and summaries).
    pub scene: Scene,
    /// Contact law, time step, width, gravity, skin and re-sort interval for the engine.
    pub dynamics: Dynamics,
}

impl Params {
    /// The parameters of a scene whose keys have been checked: the contact law, and the time
    /// step (`dt = t_c / steps_per_contact` for the two lightest grains, `m_eff = m_min/2`,
    /// `m_min = rho pi Rmin^2`, or the explicit `numerics.dt`) refused above its stability
    /// limit naming the key that set it.
    pub(super) fn of(scene: &Scene) -> Result<Params, SceneError> {
        let c = &scene.contact;
        let n = &scene.numerics;
        let modes = ModeInputs {
            kn: c.kn,
            kt: c.kt,
            mu: c.mu,
            zeta: c.zeta,
            gt: c.gt,
            m_eff: 0.5 * scene.grains.density * PI * scene.grains.r_min.powi(2),
        };
        let (request, key) = if n.dt > 0.0 {
            (StepRequest::Given(n.dt), "numerics.dt")
        } else {
            (StepRequest::Automatic { steps_per_contact: n.steps_per_contact }, "numerics.steps_per_contact")
        };
        let time_step =
            TimeStep::choose(&modes, request).map_err(|e| SceneError { key: key.into(), reason: e.to_string() })?;
        let law = ContactLaw {
            kn: c.kn,
            kt: c.kt,
            mu: c.mu,
            two_zeta_sqrt_kn: 2.0 * c.zeta * c.kn.sqrt(),
            gt: c.gt,
            limit_damping: c.limit_damping,
        };
        let dynamics = Dynamics {
            law,
            time_step,
            width: scene.width(),
            gravity: scene.gravity.g,
            skin: n.skin,
            sort_every_rebuilds: n.sort_every_rebuilds,
        };
        Ok(Params { scene: scene.clone(), dynamics })
    }
}
