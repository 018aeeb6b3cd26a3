//! Validation: every key's value checked against its range, then the typed parameters the
//! scene determines (the engine's dynamics with the time step chosen once).

use crate::engine::network_modes::stable_factor;
use crate::engine::{ContactLaw, Dynamics, ModeInputs, StepRequest, TimeStep};
use crate::scene::format::{PreparationKind, Scene, SceneError, refuse};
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
        let g = &self.grains;
        finite_in("grains.r_min", g.r_min, Range::Positive)?;
        finite_in("grains.r_max", g.r_max, Range::Positive)?;
        if g.r_max < g.r_min {
            return Err(refuse("grains.r_max", format!("Rmax = {} is smaller than Rmin = {}", g.r_max, g.r_min)));
        }
        if g.r_max > MAX_RADIUS_RATIO * g.r_min {
            return Err(refuse(
                "grains.r_min",
                format!(
                    "{:?} is below Rmax/{MAX_RADIUS_RATIO} = {} (Rmax/Rmin must be in [1, {MAX_RADIUS_RATIO}]: the cells are set by the largest grain, the time step by the smallest)",
                    g.r_min,
                    g.r_max / MAX_RADIUS_RATIO
                ),
            ));
        }
        finite_in("grains.density", g.density, Range::Positive)?;
        let c = &self.contact;
        finite_in("contact.kn", c.kn, Range::Positive)?;
        finite_in("contact.kt", c.kt, Range::NonNegative)?;
        finite_in("contact.mu", c.mu, Range::Between(0.0, MAX_MU))?;
        if c.mu > 0.0 && c.kt <= 0.0 {
            return Err(refuse(
                "contact.kt",
                "must be > 0 when contact.mu > 0 (a frictional contact needs a tangential spring)",
            ));
        }
        finite_in("contact.zeta", c.zeta, Range::Between(0.0, MAX_ZETA))?;
        finite_in("contact.gt", c.gt, Range::NonNegative)?;
        finite_in("gravity.g", self.gravity.g, Range::NonNegative)?;
        let l = &self.layer;
        if l.n_rows == 0 {
            return Err(refuse("layer.n_rows", "must be at least 1 (N = 0 grains)"));
        }
        if l.n_cols == 0 {
            return Err(refuse("layer.n_cols", "must be at least 1 (N = 0 grains)"));
        }
        finite_in("layer.v0", l.v0, Range::NonNegative)?;
        finite_in("layer.width", l.width, Range::NonNegative)?;
        let n = &self.numerics;
        finite_in("numerics.dt", n.dt, Range::NonNegative)?;
        finite_in("numerics.steps_per_contact", n.steps_per_contact, Range::Between(1.0, MAX_STEPS_PER_CONTACT))?;
        finite_in("numerics.skin", n.skin, Range::Positive)?;
        if n.skin > 2.0 * g.r_max {
            return Err(refuse(
                "numerics.skin",
                format!(
                    "{} is above the largest diameter 2 Rmax = {} (the list would hold far more pairs than touch)",
                    n.skin,
                    2.0 * g.r_max
                ),
            ));
        }
        finite_in("numerics.max_overlap_fraction", n.max_overlap_fraction, Range::Between(f64::MIN_POSITIVE, 1.0))?;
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
        self.check_resources()?;
        let e = &self.equilibrium;
        if e.max_steps == 0 {
            return Err(refuse("equilibrium.max_steps", "must be at least 1"));
        }
        if e.check_interval == 0 || e.check_interval > e.max_steps {
            return Err(refuse(
                "equilibrium.check_interval",
                format!("{} must be in [1, equilibrium.max_steps = {}]", e.check_interval, e.max_steps),
            ));
        }
        finite_in("equilibrium.bottom_force_tol", e.bottom_force_tol, Range::Positive)?;
        finite_in("equilibrium.kinetic_energy_tol", e.kinetic_energy_tol, Range::Positive)?;
        finite_in("equilibrium.static_solve_kinetic_energy", e.static_solve_kinetic_energy, Range::Positive)?;
        finite_in("equilibrium.settle_kinetic_energy", e.settle_kinetic_energy, Range::Positive)?;
        finite_in("equilibrium.settle_time_step_factor", e.settle_time_step_factor, TIME_STEP_FACTORS)?;
        let o = &self.overload;
        finite_in("overload.f0", o.f0, Range::Positive)?;
        finite_in("overload.sum_rule_tol", o.sum_rule_tol, Range::Between(f64::MIN_POSITIVE, 1.0))?;
        finite_in("overload.kinetic_energy_tol", o.kinetic_energy_tol, Range::Positive)?;
        finite_in("overload.static_solve_kinetic_energy", o.static_solve_kinetic_energy, Range::Positive)?;
        finite_in("overload.time_step_factor", o.time_step_factor, TIME_STEP_FACTORS)?;
        let params = Params::of(self)?;
        // A grain at the initial speed must not cross half the skin in one step, or the list
        // is rebuilt every step (each velocity component is at most v0).
        let drift = std::f64::consts::SQRT_2 * l.v0 * params.dynamics.dt();
        if drift > 0.5 * n.skin {
            return Err(refuse(
                "layer.v0",
                format!(
                    "{:?} moves a grain {drift:.3e} per step (dt = {:.3e}), more than half the skin numerics.skin/2 = {}",
                    l.v0,
                    params.dynamics.dt(),
                    0.5 * n.skin
                ),
            ));
        }
        self.check_preparation(params.dynamics.dt())?;
        // Last, once the scene itself is valid: its response runs' scene must be valid too
        // (their checkpoints are read back).
        let f = self.overload.time_step_factor;
        if f != 1.0 {
            self.response_scene().validate().map_err(|e| {
                refuse(
                    "overload.time_step_factor",
                    format!("{f}: the response runs' scene (time step x {f}) is refused ({e}); lower the factor"),
                )
            })?;
        }
        Ok(params)
    }

    /// Refuses a layer whose grains, neighbour cells and list would need more memory than
    /// [`memory_limit`] allows, naming the key that makes it so and the bytes it would need.
    fn check_resources(&self) -> Result<(), SceneError> {
        let (l, g) = (&self.layer, &self.grains);
        let Some(mobile) = l.n_rows.checked_mul(l.n_cols) else {
            return Err(refuse("layer.n_rows", format!("n_rows x n_cols = {} x {} overflows", l.n_rows, l.n_cols)));
        };
        let w = self.width();
        // The fixed bottom line: at most W / (2 Rmin) grains; cells of at least 2 Rmax.
        let bottom = w / (2.0 * g.r_min) + 1.0;
        let cell = 2.0 * g.r_max;
        let height = (l.n_rows as f64 + 2.0) * cell;
        let cells = (w / cell + 1.0) * (height / cell + 1.0);
        let need = (mobile as f64 + bottom) * BYTES_PER_GRAIN + cells * BYTES_PER_CELL;
        let limit = memory_limit() as f64;
        if need > limit {
            let key = if bottom * BYTES_PER_GRAIN > 0.5 * limit || cells * BYTES_PER_CELL > 0.5 * limit {
                "layer.width"
            } else {
                "layer.n_rows"
            };
            return Err(refuse(
                key,
                format!(
                    "a layer of {mobile} mobile grains, {bottom:.3e} bottom grains and {cells:.3e} cells needs about {need:.3e} bytes, above the limit {limit:.3e} (half the machine's memory, or GRANRESP_MAX_MEMORY)"
                ),
            ));
        }
        Ok(())
    }
}

impl Scene {
    /// The deposition's settling: its time step `dt` and the largest multiple of it the
    /// settling stage may take, [`Scene::settle_time_step_factor`] (None when that is at most
    /// 1: the stage only ever coarsens the step; or for a scene that [`Scene::validate`]
    /// refuses); the run checks each settling step against its contact network
    /// ([`crate::protocol::equilibrate`]).
    pub fn settling_steps(&self) -> Option<(TimeStep, f64)> {
        let f = self.settle_time_step_factor();
        let fine = Params::of(self).ok()?.dynamics.time_step;
        (f > 1.0).then_some((fine, f))
    }

    /// The time step of the response runs ([`Scene::response_scene`]), refused when unstable.
    pub fn response_time_step(&self) -> Result<TimeStep, SceneError> {
        Ok(Params::of(&self.response_scene())?.dynamics.time_step)
    }

    /// `overload.time_step_factor`, lowered ([`stable_factor`]) so that the response runs'
    /// step stays below [`crate::engine::network_modes::NETWORK_STEP_MARGIN`] of one pair's
    /// stability limit ([`TimeStep::limit`]); the reference's contact network may lower it
    /// further ([`crate::response::overload::Reference::new`]). Unchanged for a scene whose own
    /// step is refused.
    pub fn response_time_step_factor(&self) -> f64 {
        self.stable_at_pair_limit(self.overload.time_step_factor)
    }

    /// `equilibrium.settle_time_step_factor`, lowered like [`Scene::response_time_step_factor`].
    pub fn settle_time_step_factor(&self) -> f64 {
        self.stable_at_pair_limit(self.equilibrium.settle_time_step_factor)
    }

    fn stable_at_pair_limit(&self, requested: f64) -> f64 {
        match Params::of(self) {
            Ok(p) => stable_factor(requested, p.dynamics.dt(), p.dynamics.time_step.limit),
            Err(_) => requested,
        }
    }
}

/// Largest `Rmax / Rmin` accepted.
pub const MAX_RADIUS_RATIO: f64 = 100.0;
/// Largest Coulomb coefficient accepted (beyond it a contact never slides in practice).
pub const MAX_MU: f64 = 1e3;
/// Largest normal damping ratio accepted (the damped mode's stability limit falls like `1/zeta`).
pub const MAX_ZETA: f64 = 100.0;
/// Smallest `overload.time_step_factor` accepted (a response step a millionth of the layer's
/// would take a million times the steps).
pub const MIN_TIME_STEP_FACTOR: f64 = 1e-6;
/// Largest number of steps per contact duration accepted.
pub const MAX_STEPS_PER_CONTACT: f64 = 1e6;
/// The range of the time-step factors (`overload.time_step_factor`,
/// `equilibrium.settle_time_step_factor`).
const TIME_STEP_FACTORS: Range = Range::Between(MIN_TIME_STEP_FACTOR, MAX_STEPS_PER_CONTACT);
/// Upper bound of the bytes a grain costs (state, list, pair states, step scratch, tables).
const BYTES_PER_GRAIN: f64 = 1024.0;
/// Bytes a neighbour cell costs (start index, fill cursor, key).
const BYTES_PER_CELL: f64 = 16.0;

/// What a value must be, besides finite.
#[derive(Clone, Copy)]
enum Range {
    Positive,
    NonNegative,
    /// In `[lo, hi]`.
    Between(f64, f64),
}

/// Refuses a non-finite value, or one outside `range`, naming `key`.
fn finite_in(key: &str, v: f64, range: Range) -> Result<(), SceneError> {
    let (ok, want) = match range {
        Range::Positive => (v > 0.0, "a finite number > 0".to_string()),
        Range::NonNegative => (v >= 0.0, "a finite number >= 0".to_string()),
        Range::Between(lo, hi) if lo == f64::MIN_POSITIVE => (v > 0.0 && v <= hi, format!("a number in (0, {hi}]")),
        Range::Between(lo, hi) => (v >= lo && v <= hi, format!("a number in [{lo}, {hi}]")),
    };
    if v.is_finite() && ok { Ok(()) } else { Err(refuse(key, format!("must be {want}, got {v:?}"))) }
}

/// Bytes a run may plan to hold: `GRANRESP_MAX_MEMORY` (bytes) if set, else half of the
/// machine's memory (`MemTotal` of `/proc/meminfo`), else 8 GiB.
pub fn memory_limit() -> u64 {
    if let Some(v) = std::env::var("GRANRESP_MAX_MEMORY").ok().and_then(|v| v.trim().parse::<u64>().ok()) {
        return v;
    }
    let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines().find(|l| l.starts_with("MemTotal:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
    });
    total_kib.map(|k| k * 1024 / 2).unwrap_or(8 << 30)
}

/// Largest `|preparation.vx_over_sqrt_gd|` accepted: a grain falling from the grid's top
/// reaches `sqrt(2 g H)`, a few `sqrt(g <D>)`; beyond 10 the layer is thrown sideways, not rained.
pub const MAX_OBLIQUE_VX: f64 = 10.0;
/// Largest `preparation.vacancies` accepted (beyond it the "crystal" is a loose pile).
pub const MAX_VACANCIES: f64 = 0.25;
/// Largest `preparation.max_fall_speed` accepted: `1e3 sqrt(g <D>)` is the free-fall speed
/// from `5e5 <D>`, higher than the top of any grid the memory limit allows (a 1:4 grid that
/// tall holds about 1e11 grains), so a larger cap would cap nothing.
pub const MAX_FALL_SPEED: f64 = 1e3;
/// Largest `|preparation.shear_strain|` accepted: beyond a strain of order 1 the "sheared
/// layer" is a steady granular flow, not a shear history of the rained layer.
pub const MAX_SHEAR_STRAIN: f64 = 1.0;

impl Scene {
    /// Checks the `[preparation]` keys: each in its range, set only for the kind it applies
    /// to; a crystal needs the lattice's own width `n_cols 2 Rmax` and at least one grain; the
    /// oblique rain's fastest initial grain, `sqrt((|vx| + v0)^2 + v0^2)`, must not cross half
    /// the skin in one step of `dt`.
    fn check_preparation(&self, dt: f64) -> Result<(), SceneError> {
        let p = &self.preparation;
        finite_in("preparation.vx_over_sqrt_gd", p.vx_over_sqrt_gd.abs(), Range::Between(0.0, MAX_OBLIQUE_VX))
            .map_err(|_| {
                refuse(
                    "preparation.vx_over_sqrt_gd",
                    format!("must be a number in [-{MAX_OBLIQUE_VX}, {MAX_OBLIQUE_VX}], got {:?}", p.vx_over_sqrt_gd),
                )
            })?;
        finite_in("preparation.vacancies", p.vacancies, Range::Between(0.0, MAX_VACANCIES))?;
        let only_for = |key: &str, kind: &str| {
            refuse(key, format!("applies only to preparation.kind = \"{kind}\" (this scene's kind is {:?})", p.kind))
        };
        if p.vx_over_sqrt_gd != 0.0 && p.kind != PreparationKind::ObliqueRain {
            return Err(only_for("preparation.vx_over_sqrt_gd", "oblique-rain"));
        }
        if p.vacancies != 0.0 && p.kind != PreparationKind::Crystal {
            return Err(only_for("preparation.vacancies", "crystal"));
        }
        if p.shear_strain != 0.0 && p.kind != PreparationKind::Sheared {
            return Err(only_for("preparation.shear_strain", "sheared"));
        }
        finite_in("preparation.max_fall_speed", p.max_fall_speed, Range::Between(0.0, MAX_FALL_SPEED))?;
        if p.max_fall_speed != 0.0 && matches!(p.kind, PreparationKind::Crystal | PreparationKind::Compressed) {
            return Err(refuse(
                "preparation.max_fall_speed",
                format!(
                    "applies only to the rain kinds (rain, oblique-rain, sheared); a {} layer does not fall",
                    if p.kind == PreparationKind::Crystal { "crystal" } else { "compressed" }
                ),
            ));
        }
        if p.max_fall_speed != 0.0 && p.max_fall_speed <= p.vx_over_sqrt_gd.abs() {
            return Err(refuse(
                "preparation.max_fall_speed",
                format!(
                    "{} must exceed |preparation.vx_over_sqrt_gd| = {} (the cap would slow the oblique rain's mean drift)",
                    p.max_fall_speed,
                    p.vx_over_sqrt_gd.abs()
                ),
            ));
        }
        let gamma = p.shear_strain.abs();
        if p.kind == PreparationKind::Sheared && !(gamma > 0.0 && gamma <= MAX_SHEAR_STRAIN) {
            return Err(refuse(
                "preparation.shear_strain",
                format!(
                    "must be a number in [-{MAX_SHEAR_STRAIN}, {MAX_SHEAR_STRAIN}] other than 0 for preparation.kind = \"sheared\", got {:?}",
                    p.shear_strain
                ),
            ));
        }
        if p.kind == PreparationKind::Crystal {
            let lattice = self.layer.n_cols as f64 * 2.0 * self.grains.r_max;
            if self.layer.width != 0.0 && self.layer.width != lattice {
                return Err(refuse(
                    "layer.width",
                    format!(
                        "{} differs from the crystal's lattice width n_cols * 2 Rmax = {lattice} (give 0: the bottom line must match the lattice)",
                        self.layer.width
                    ),
                ));
            }
            if self.n_mobile() == 0 {
                return Err(refuse(
                    "preparation.vacancies",
                    format!("{} empties all {} sites", p.vacancies, self.layer.n_rows * self.layer.n_cols),
                ));
            }
        }
        let v0 = self.layer.v0;
        let vx = p.vx_over_sqrt_gd.abs() * (self.gravity.g * self.mean_diameter()).sqrt();
        let drift = ((vx + v0).powi(2) + v0 * v0).sqrt() * dt;
        if drift > 0.5 * self.numerics.skin {
            return Err(refuse(
                "preparation.vx_over_sqrt_gd",
                format!(
                    "{:?} moves a grain {drift:.3e} per step (dt = {dt:.3e}), more than half the skin numerics.skin/2 = {}",
                    p.vx_over_sqrt_gd,
                    0.5 * self.numerics.skin
                ),
            ));
        }
        Ok(())
    }
}
