//! Validation: every key's value checked against its range, then the typed parameters the
//! scene determines (the engine's dynamics with the time step chosen once).

use crate::engine::{ContactLaw, Dynamics, ModeInputs, StepRequest, TimeStep};
use crate::scene::format::{Scene, SceneError, refuse};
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
    fn of(scene: &Scene) -> Result<Params, SceneError> {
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

impl Scene {
    /// Parses and validates a TOML scene into its [`Params`]: syntax errors, unknown keys, wrong types, a wrong
    /// `version` and every refusal of [`Scene::validate`] give one line naming the dotted key
    /// (`contact.kk: unknown key (line 5) ...`), or the line when no key applies.
    pub fn from_toml(text: &str) -> Result<Params, SceneError> {
        Scene::parse_toml(text)?.validate()
    }

    /// Checks every parameter and chooses the time step; the first impossible value is
    /// refused naming its key.
    pub fn validate(&self) -> Result<Params, SceneError> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(refuse(key, format!("must be a finite number > 0, got {v}")))
            }
        };
        let non_negative = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(refuse(key, format!("must be a finite number >= 0, got {v}")))
            }
        };
        let g = &self.grains;
        positive("grains.r_min", g.r_min)?;
        positive("grains.r_max", g.r_max)?;
        if g.r_max < g.r_min {
            return Err(refuse("grains.r_max", format!("Rmax = {} is smaller than Rmin = {}", g.r_max, g.r_min)));
        }
        positive("grains.density", g.density)?;
        let c = &self.contact;
        positive("contact.kn", c.kn)?;
        non_negative("contact.kt", c.kt)?;
        non_negative("contact.mu", c.mu)?;
        if c.mu > 0.0 && c.kt <= 0.0 {
            return Err(refuse(
                "contact.kt",
                "must be > 0 when contact.mu > 0 (a frictional contact needs a tangential spring)",
            ));
        }
        non_negative("contact.zeta", c.zeta)?;
        non_negative("contact.gt", c.gt)?;
        non_negative("gravity.g", self.gravity.g)?;
        let l = &self.layer;
        if l.n_rows == 0 {
            return Err(refuse("layer.n_rows", "must be at least 1 (N = 0 grains)"));
        }
        if l.n_cols == 0 {
            return Err(refuse("layer.n_cols", "must be at least 1 (N = 0 grains)"));
        }
        non_negative("layer.v0", l.v0)?;
        non_negative("layer.width", l.width)?;
        let n = &self.numerics;
        non_negative("numerics.dt", n.dt)?;
        positive("numerics.steps_per_contact", n.steps_per_contact)?;
        positive("numerics.skin", n.skin)?;
        positive("numerics.max_overlap_fraction", n.max_overlap_fraction)?;
        let min_width = 2.0 * 2.0 * g.r_max + n.skin;
        let w = self.width();
        if w.is_nan() || w < min_width {
            let which =
                if l.width > 0.0 { format!("width {w}") } else { format!("width {w} (automatic, n_cols * 2 Rmax)") };
            return Err(refuse(
                "layer.width",
                format!("{which} is smaller than two largest grains plus the skin, 4 Rmax + skin = {min_width}"),
            ));
        }
        let e = &self.equilibrium;
        if e.check_interval == 0 {
            return Err(refuse("equilibrium.check_interval", "must be at least 1 step"));
        }
        positive("equilibrium.bottom_force_tol", e.bottom_force_tol)?;
        positive("equilibrium.kinetic_energy_tol", e.kinetic_energy_tol)?;
        positive("equilibrium.static_solve_kinetic_energy", e.static_solve_kinetic_energy)?;
        if e.max_steps == 0 {
            return Err(refuse("equilibrium.max_steps", "must be at least 1"));
        }
        non_negative("overload.f0", self.overload.f0)?;
        positive("overload.sum_rule_tol", self.overload.sum_rule_tol)?;
        positive("overload.kinetic_energy_tol", self.overload.kinetic_energy_tol)?;
        Params::of(self)
    }
}
