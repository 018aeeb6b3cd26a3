//! The scene file format: the serde structs of every section with their defaults, the
//! paper presets, and the TOML parser whose errors name the key (syntax, unknown keys, types,
//! version). Validation of the values is [`crate::scene::validate`]'s.

use serde::{Deserialize, Serialize};

/// The scene format version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// A complete scene. `deny_unknown_fields` everywhere: a misspelt key is an error, not a
/// silently ignored parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene format version; must equal [`SCENE_VERSION`].
    pub version: u32,
    /// `[grains]`: radius distribution and areal density.
    #[serde(default)]
    pub grains: GrainParams,
    /// `[contact]`: the contact law's stiffnesses, damping and friction.
    #[serde(default)]
    pub contact: ContactParams,
    /// `[gravity]`: the gravity `g`.
    #[serde(default)]
    pub gravity: GravityParams,
    /// `[layer]`: the layer prepared for deposition.
    #[serde(default)]
    pub layer: LayerParams,
    /// `[numerics]`: time step, neighbour lists and re-ordering.
    #[serde(default)]
    pub numerics: NumericsParams,
    /// `[equilibrium]`: the equilibrium criteria.
    #[serde(default)]
    pub equilibrium: EquilibriumParams,
    /// `[overload]`: the surface overload.
    #[serde(default)]
    pub overload: OverloadParams,
    /// `[preparation]`: how the layer is made before the run to equilibrium. Absent from the
    /// serialized scene when it is the default rain, so the scenes (and the checkpoints that
    /// hold them) of rained layers keep their bytes.
    #[serde(default, skip_serializing_if = "PreparationParams::is_rain")]
    pub preparation: PreparationParams,
}

/// How the mobile grains are placed and launched before the deposition's run to
/// equilibrium (README, Preparation histories). Every kind ends with the same five criteria.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreparationKind {
    /// SPEC section 4: a square grid of spacing `2 Rmax` rained with random velocities.
    #[default]
    Rain,
    /// The same rain with a mean horizontal velocity `vx_over_sqrt_gd sqrt(g <D>)` added to
    /// every grain's random one.
    ObliqueRain,
    /// A triangular packing: rows `sqrt(3) Rmax` apart, grains `2 Rmax` apart in a row, every
    /// other row shifted by `Rmax`, on a matching bottom line of `n_cols` grains `2 Rmax` apart;
    /// a fraction `vacancies` of the sites left empty. Equal disks when `Rmin = Rmax`.
    Crystal,
    /// The rain brought to rest, then sheared quasi-statically by `shear_strain` in affine
    /// increments `x += d_gamma y` of the mobile grains over the fixed bottom line
    /// ([`crate::protocol::shear`]), the shear not reversed.
    Sheared,
    /// The rain's grid without gravity compressed isotropically (periodic width and height
    /// together) between its bottom line and a top wall to a set pressure, then put on a
    /// fresh bottom line under gravity with the top freed ([`crate::protocol::compress`]).
    Compressed,
}

/// The `[preparation]` section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PreparationParams {
    /// Which preparation: `rain` (default), `oblique-rain`, `crystal`, `sheared`, `compressed`.
    pub kind: PreparationKind,
    /// `oblique-rain`: mean horizontal velocity of the falling grains in units of
    /// `sqrt(g <D>)` (positive: towards +x).
    pub vx_over_sqrt_gd: f64,
    /// `crystal`: fraction of the lattice sites left empty, in `[0, 0.25]`; the number of
    /// vacancies is `round(vacancies * n_rows * n_cols)`, their sites drawn at random.
    pub vacancies: f64,
    /// `sheared`: the simple shear strain `gamma` applied to the rested rain (positive: the
    /// top moves towards +x relative to the bottom), `0 < |gamma| <= 1`. Left out of the
    /// serialized scene when 0, so that the other kinds' scenes keep their bytes.
    #[serde(skip_serializing_if = "is_zero")]
    pub shear_strain: f64,
    /// The rain kinds (`rain`, `oblique-rain`, `sheared`): the largest speed of a falling
    /// grain in units of `sqrt(g <D>)`, `0` for none (SPEC's free fall). Above it a grain's
    /// velocity is scaled down to it during the fall ([`crate::protocol::fall`]), as a
    /// terminal velocity would; a tall grid then lands at the impact speeds of a lower one.
    /// Left out of the serialized scene when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub max_fall_speed: f64,
}

/// True for `0.0` (a key left out of the serialized scene at its default).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// True for `false` (a key left out of the serialized scene at its old default).
fn is_false(v: &bool) -> bool {
    !*v
}

impl Default for PreparationParams {
    fn default() -> Self {
        Self {
            kind: PreparationKind::Rain,
            vx_over_sqrt_gd: 0.0,
            vacancies: 0.0,
            shear_strain: 0.0,
            max_fall_speed: 0.0,
        }
    }
}

impl PreparationParams {
    /// True for the default preparation (SPEC's rain with no extra key set).
    pub fn is_rain(&self) -> bool {
        *self == PreparationParams::default()
    }
}

/// Grain size distribution and material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GrainParams {
    /// Smallest radius `Rmin`; radii are uniform in `[Rmin, Rmax]`.
    pub r_min: f64,
    /// Largest radius `Rmax` (the paper: `2 Rmin`).
    pub r_max: f64,
    /// Areal density `rho`: mass `m = rho pi r^2`, moment of inertia `m r^2 / 2`.
    pub density: f64,
}

/// Contact law (SPEC section 2): Kelvin-Voigt normal force and Coulomb-limited tangential spring.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// Normal stiffness `kn` (force per length).
    pub kn: f64,
    /// Tangential stiffness `kt` (force per length).
    pub kt: f64,
    /// Coulomb friction coefficient `mu`; `mu = 0` makes a frictionless scene (no history, no rotation).
    pub mu: f64,
    /// Normal damping ratio `zeta`: `gn = 2 zeta sqrt(m_eff kn)`; 1 is critical damping.
    pub zeta: f64,
    /// Tangential viscous damping coefficient `gt` (force per velocity), default 0.
    pub gt: f64,
    /// Clip the normal force at zero (`fn >= 0`, no cohesion), as SPEC section 2 says.
    /// `false` lets the dashpot pull at the end of a collision (LAMMPS' default without
    /// `limit_damping`); then the textbook restitution `exp(-pi zeta/sqrt(1-zeta^2))` holds exactly.
    pub limit_damping: bool,
}

/// Gravity `(0, -g)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GravityParams {
    /// Gravitational acceleration `g` (downwards).
    pub g: f64,
}

/// The layer prepared for deposition (SPEC section 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LayerParams {
    /// Rows of the initial grid (`N = n_rows * n_cols` mobile grains).
    pub n_rows: usize,
    /// Columns of the initial grid; the paper's aspect ratio is `n_cols = 4 n_rows`.
    pub n_cols: usize,
    /// Uniform initial velocity components in `[-v0, v0]` (units `sqrt(g <D>)`).
    pub v0: f64,
    /// Periodic width `W`; 0 means the grid's width `n_cols * 2 Rmax`.
    pub width: f64,
}

/// Time step, neighbour lists and re-ordering.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsParams {
    /// Time step; 0 means automatic: `t_c / steps_per_contact` for the stiffest mode.
    pub dt: f64,
    /// Steps per undamped contact duration `t_c` of the stiffest mode when `dt = 0`.
    pub steps_per_contact: f64,
    /// Verlet skin (length): pairs closer than `r_i + r_j + skin` are listed; the list is
    /// rebuilt when a grain has moved more than `skin / 2` since the last build.
    pub skin: f64,
    /// Re-sort grains into Morton order every this many neighbour rebuilds (0: never).
    pub sort_every_rebuilds: u32,
    /// A run stops as blown up when an overlap exceeds this fraction of the smaller radius.
    pub max_overlap_fraction: f64,
}

/// The steps at `factor` times the time step that last as long as `steps` at it:
/// `steps / factor`, rounded, at least 1.
pub fn steps_at_factor(steps: u64, factor: f64) -> u64 {
    ((steps as f64 / factor).round() as u64).max(1)
}

impl NumericsParams {
    /// The numerics with `f` times the time step: `dt` times `f` when given, else
    /// `steps_per_contact` divided by it.
    pub fn time_step_times(&self, f: f64) -> NumericsParams {
        let mut n = self.clone();
        if n.dt > 0.0 {
            n.dt *= f;
        } else {
            n.steps_per_contact /= f;
        }
        n
    }
}

/// The equilibrium criteria (SPEC section 4), tested every `check_interval` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EquilibriumParams {
    /// Steps between two tests of the criteria (the paper: 100).
    pub check_interval: u64,
    /// Criterion 3: relative tolerance on (bottom force - weight - overloads) / (weight + overloads).
    pub bottom_force_tol: f64,
    /// Criterion 5: kinetic energy per grain below this, in units of `<m> g <D>`.
    pub kinetic_energy_tol: f64,
    /// Criterion 4: least number of contacts of every mobile grain.
    pub min_contacts: u32,
    /// Give up (an error of the run) after this many steps without equilibrium.
    pub max_steps: u64,
    /// Finish the deposition with a static solve ([`crate::protocol::statics`]) once criteria
    /// 1, 2 and 4 have held at this many consecutive tests (default 10: 1,000 steps without a
    /// contact made, broken or at the Coulomb limit) and the kinetic energy per grain is
    /// below `static_solve_kinetic_energy`; the MD then checks all five criteria on the
    /// solved state. 0: never, the deposition is MD to the end (the protocol before
    /// session 6, bit for bit).
    pub static_solve_quiet_tests: u32,
    /// Kinetic energy per grain (`<m> g <D>`) below which a deposition's static solve may be
    /// tried (default `1e-5`: the layer has stopped slipping and only rings elastically; the
    /// solve itself refuses a state that still slides, README, Model choices).
    pub static_solve_kinetic_energy: f64,
    /// The static solves of the deposition and of the response runs accept contacts creeping
    /// at the Coulomb limit (issue 13): a solve is tried once criteria 1 and 4 (not 2) have
    /// held at the quiet tests asked and the kinetic energy is low, the creeping contacts
    /// finish their slip inside the solve under the engine's return mapping, and the solved
    /// state must have no contact at the limit ([`crate::protocol::statics::Slips::Finish`]).
    /// False: a solve waits for no contact at the limit and refuses one at any iterate (the
    /// protocol before, bit for bit). Left out of the serialized scene when false, so the
    /// scenes (and the checkpoints that hold them) written before the key keep their bytes.
    #[serde(skip_serializing_if = "is_false")]
    pub static_solve_creep: bool,
    /// The deposition's runs to equilibrium step at up to this multiple of `dt` (and test the
    /// criteria every `check_interval` divided by it, the same physical time) once the
    /// kinetic energy per grain has fallen below `settle_kinetic_energy`: the rain's
    /// collisions are resolved at `dt`, the slow creep that follows at the coarser step; the
    /// layer is saved at `dt` again. Every 10 test intervals of that stage the step is chosen
    /// again as the largest quarter multiple of `dt`, at most this factor, below 0.8 of the
    /// contact network's stability limit ([`crate::engine::network_modes`]; a crystal of
    /// equal disks takes 2.25-3.5 `dt`). Default [`SETTLE_TIME_STEP_FACTOR`] = 4 (since
    /// session 10): the paper's rain layers in 3.3-3.9 times fewer steps than MD to rest, with
    /// the statistics of MD to rest within a fifth of their spread over the seeds, and every
    /// crystal at the equilibrium of its run at `dt` (PERF.md, sessions 9 and 10); 1 (or
    /// less: the stage never refines the step) is the protocol before, bit for bit. The response runs have their own step
    /// (`overload.time_step_factor`). Left out of a serialized scene at 1, so the scenes and
    /// checkpoints of the protocol before keep their bytes: a checkpoint whose scene lacks
    /// the key is read with 1 ([`crate::io::checkpoint`]); a scene file that lacks it gets
    /// the default.
    #[serde(skip_serializing_if = "is_legacy_settle_time_step_factor")]
    pub settle_time_step_factor: f64,
    /// Kinetic energy per grain (`<m> g <D>`) below which the deposition steps at
    /// `settle_time_step_factor` times `dt`, default [`SETTLE_KINETIC_ENERGY`] = `1e-2` (the
    /// rain has landed: rms speed ~0.14 `sqrt(g <D>)`, the layer flows slowly and creeps).
    /// Left out of the serialized scene at its default.
    #[serde(skip_serializing_if = "is_settle_kinetic_energy")]
    pub settle_kinetic_energy: f64,
}

/// Default of `equilibrium.settle_time_step_factor`.
pub const SETTLE_TIME_STEP_FACTOR: f64 = 4.0;

/// `equilibrium.settle_time_step_factor` of a checkpoint whose scene lacks the key: the
/// default before session 10, when it was left out of serialized scenes at that default.
pub const LEGACY_SETTLE_TIME_STEP_FACTOR: f64 = 1.0;

/// Default of `equilibrium.settle_kinetic_energy`.
pub const SETTLE_KINETIC_ENERGY: f64 = 1e-2;

/// True at [`LEGACY_SETTLE_TIME_STEP_FACTOR`] (left out of serialized scenes).
fn is_legacy_settle_time_step_factor(v: &f64) -> bool {
    v.to_bits() == LEGACY_SETTLE_TIME_STEP_FACTOR.to_bits()
}

/// True at the default of `equilibrium.settle_kinetic_energy` (left out of serialized scenes).
fn is_settle_kinetic_energy(v: &f64) -> bool {
    v.to_bits() == SETTLE_KINETIC_ENERGY.to_bits()
}

/// The overload of SPEC section 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OverloadParams {
    /// Overload `F0` in units of the mean grain weight `<m> g`.
    pub f0: f64,
    /// Steps of the linear ramp from 0 to `F0`, counted at the layer's `dt`: the overload
    /// runs, at `time_step_factor` times it, take `ramp_steps / time_step_factor` steps of
    /// their own (the same physical time, [`Scene::response_scene`]).
    pub ramp_steps: u64,
    /// Tolerance of the sum rule `|integral of delta sigma_zz dx - F0| / F0` (and of the
    /// horizontal balance); the response runs tighten criterion 3 to a tenth of it, relative
    /// to `F0` rather than to the whole weight.
    pub sum_rule_tol: f64,
    /// Criterion 5 of the response runs, kinetic energy per grain in `<m> g <D>`: the loaded
    /// layer must be at rest well beyond the deposition's threshold for the sum rule and the
    /// horizontal balance to hold to ~1e-4 of `F0` (README, Response choices).
    pub kinetic_energy_tol: f64,
    /// The response runs (the unloaded reference and every overload) finish with a static
    /// solve once criteria 1, 2 and 4 have held at this many consecutive tests and the kinetic
    /// energy is below `static_solve_kinetic_energy`; 0: MD to the end (the paper's method).
    pub static_solve_quiet_tests: u32,
    /// Kinetic energy per grain (`<m> g <D>`) below which a response run tries its static
    /// solve, default [`RESPONSE_STATIC_SOLVE_KE`] = `1e-5` (as the deposition's): the
    /// contact network has stopped changing and only rings elastically. Before session 8 it
    /// was the deposition's criterion 5 (`equilibrium.kinetic_energy_tol`, `1e-8`; set to it,
    /// the old protocol bit for bit), which waits for the slowest elastic modes to decay
    /// (PERF.md, issue 13: 29% fewer steps per point at the same ensemble). Left out of
    /// the serialized scene at its default, so that scenes and checkpoints keep their bytes.
    #[serde(skip_serializing_if = "is_response_static_solve_ke")]
    pub static_solve_kinetic_energy: f64,
    /// The response runs step at this multiple of the layer's time step, default
    /// [`RESPONSE_TIME_STEP_FACTOR`] = 4 (`dt = t_c/12.5` at the default
    /// `numerics.steps_per_contact = 50`); their ramp, test interval and step budget, given in
    /// steps of the layer's `dt`, are divided by it so that they last the same physical time
    /// ([`Scene::response_scene`]). The unloaded reference still relaxes at the layer's own
    /// `dt`, so the linear method is unchanged. A response ends in a static equilibrium
    /// reached quasi-statically, which the coarser step leaves the same to ~1e-4 (PERF.md,
    /// session 9); 1 gives the protocol before session 9 bit for bit. Left out of the
    /// serialized scene at its default, so that scenes and checkpoints keep their bytes.
    #[serde(skip_serializing_if = "is_response_time_step_factor")]
    pub time_step_factor: f64,
}

/// Default of `overload.static_solve_kinetic_energy`.
pub const RESPONSE_STATIC_SOLVE_KE: f64 = 1e-5;

/// True at the default of `overload.static_solve_kinetic_energy` (left out of serialized scenes).
fn is_response_static_solve_ke(v: &f64) -> bool {
    v.to_bits() == RESPONSE_STATIC_SOLVE_KE.to_bits()
}

/// Default of `overload.time_step_factor`.
pub const RESPONSE_TIME_STEP_FACTOR: f64 = 4.0;

/// True at the default of `overload.time_step_factor` (left out of serialized scenes).
fn is_response_time_step_factor(v: &f64) -> bool {
    v.to_bits() == RESPONSE_TIME_STEP_FACTOR.to_bits()
}

impl Default for GrainParams {
    fn default() -> Self {
        Self { r_min: 1.0 / 3.0, r_max: 2.0 / 3.0, density: 1.0 }
    }
}
impl Default for ContactParams {
    fn default() -> Self {
        Self { kn: 1000.0, kt: 750.0, mu: 0.5, zeta: 1.0, gt: 0.0, limit_damping: true }
    }
}
impl Default for GravityParams {
    fn default() -> Self {
        Self { g: 1.0 }
    }
}
impl Default for LayerParams {
    fn default() -> Self {
        Self { n_rows: 20, n_cols: 80, v0: 0.2, width: 0.0 }
    }
}
impl Default for NumericsParams {
    fn default() -> Self {
        Self { dt: 0.0, steps_per_contact: 50.0, skin: 0.1, sort_every_rebuilds: 20, max_overlap_fraction: 0.5 }
    }
}
impl Default for EquilibriumParams {
    fn default() -> Self {
        Self {
            check_interval: 100,
            bottom_force_tol: 1e-4,
            kinetic_energy_tol: 1e-8,
            min_contacts: 2,
            max_steps: 20_000_000,
            static_solve_quiet_tests: 10,
            static_solve_kinetic_energy: 1e-5,
            static_solve_creep: false,
            settle_time_step_factor: SETTLE_TIME_STEP_FACTOR,
            settle_kinetic_energy: SETTLE_KINETIC_ENERGY,
        }
    }
}
impl Default for OverloadParams {
    fn default() -> Self {
        Self {
            f0: 5.0,
            ramp_steps: 10_000,
            sum_rule_tol: 0.01,
            kinetic_energy_tol: 1e-12,
            static_solve_quiet_tests: 10,
            static_solve_kinetic_energy: RESPONSE_STATIC_SOLVE_KE,
            time_step_factor: RESPONSE_TIME_STEP_FACTOR,
        }
    }
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            version: SCENE_VERSION,
            grains: GrainParams::default(),
            contact: ContactParams::default(),
            gravity: GravityParams::default(),
            layer: LayerParams::default(),
            numerics: NumericsParams::default(),
            equilibrium: EquilibriumParams::default(),
            overload: OverloadParams::default(),
            preparation: PreparationParams::default(),
        }
    }
}

/// A refused scene: the offending key and why, printed as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct SceneError {
    /// Dotted TOML key, e.g. `contact.kn`.
    pub key: String,
    /// What is wrong with its value.
    pub reason: String,
}

pub(super) fn refuse(key: &str, reason: impl Into<String>) -> SceneError {
    SceneError { key: key.to_string(), reason: reason.into() }
}

/// 1-based line of a byte offset.
fn line_of(text: &str, pos: usize) -> usize {
    let pos = pos.min(text.len());
    text.as_bytes()[..pos].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Collapses a (possibly multi-line) message into one trimmed line.
fn one_line(msg: &str) -> String {
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn dotted(prefix: &str, key: &str) -> String {
    if prefix.is_empty() { key.to_string() } else { format!("{prefix}.{key}") }
}

/// Refuses the first key of `doc` that `schema` (the serialized default scene) does not know,
/// naming its dotted path, its line and the keys that would have been accepted there.
fn check_known_keys(
    text: &str,
    doc: &toml::de::DeTable<'_>,
    schema: &toml::Table,
    prefix: &str,
) -> Result<(), SceneError> {
    let mut entries: Vec<_> = doc.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (key, value) in entries {
        let name: &str = key.get_ref();
        let path = dotted(prefix, name);
        match schema.get(name) {
            None => {
                let known: Vec<&str> = schema.keys().map(String::as_str).collect();
                let place = if prefix.is_empty() { "at the top level".to_string() } else { format!("in [{prefix}]") };
                return Err(refuse(
                    &path,
                    format!(
                        "unknown key (line {}); known keys {place}: {}",
                        line_of(text, key.span().start),
                        known.join(", ")
                    ),
                ));
            }
            Some(toml::Value::Table(sub)) => {
                // A non-table value here is a type error, reported by the deserializer.
                if let Some(inner) = value.get_ref().as_table() {
                    check_known_keys(text, inner, sub, &path)?;
                }
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The dotted key whose key or (non-table) value span holds the byte offset `pos`.
fn key_at(doc: &toml::de::DeTable<'_>, pos: usize, prefix: &str) -> Option<String> {
    for (key, value) in doc.iter() {
        let path = dotted(prefix, key.get_ref());
        if let Some(inner) = value.get_ref().as_table() {
            if let Some(found) = key_at(inner, pos, &path) {
                return Some(found);
            }
        } else if key.span().contains(&pos) || value.span().contains(&pos) {
            return Some(path);
        }
    }
    None
}

/// The paper's sizes: `paper-N` with `N = n_rows * 4 n_rows`.
pub const PRESETS: [(&str, usize); 5] =
    [("paper-100", 5), ("paper-400", 10), ("paper-1600", 20), ("paper-3600", 30), ("paper-6400", 40)];

/// The preparation presets, `SIZE` being `N` of a paper preset (100 ... 6400): each is the
/// paper preset of that size with another `[preparation]` (README, Preparation histories).
pub const PREPARATION_PRESETS: [(&str, &str); 7] = [
    ("paper-SIZE-oblique", "the rain with a mean horizontal velocity sqrt(g <D>) (preparation.vx_over_sqrt_gd = 1)"),
    (
        "paper-SIZE-sheared",
        "the rain at rest, then sheared by gamma = 0.3, top towards +x (preparation.shear_strain = 0.3)",
    ),
    (
        "paper-SIZE-compressed",
        "the rain's grid compressed isotropically without gravity to half its weight per width, then freed under gravity",
    ),
    ("crystal-SIZE", "a triangular crystal of equal disks (Rmin = Rmax = <D>/2), at rest, mu = 0.5"),
    ("crystal-SIZE-frictionless", "the same crystal with mu = 0"),
    ("crystal-SIZE-disordered", "the crystal with 3% polydispersity (Rmin, Rmax = <D>/2 (1 -+ 0.03)) and 2% vacancies"),
    ("crystal-SIZE-disordered-frictionless", "the disordered crystal with mu = 0"),
];

/// Shear strain of the `paper-SIZE-sheared` presets.
const PRESET_SHEAR_STRAIN: f64 = 0.3;
/// Polydispersity `(Rmax - Rmin) / (Rmax + Rmin)` of the disordered crystal presets.
const DISORDERED_POLYDISPERSITY: f64 = 0.03;
/// Vacancy fraction of the disordered crystal presets.
const DISORDERED_VACANCIES: f64 = 0.02;

impl Scene {
    /// The scene of a named preset: `paper-100` ... `paper-6400`, or one of
    /// [`PREPARATION_PRESETS`] with `SIZE` one of those sizes (`crystal-400`, ...).
    pub fn preset(name: &str) -> Result<Scene, SceneError> {
        if let Some(&(_, rows)) = PRESETS.iter().find(|(n, _)| *n == name) {
            let mut s = Scene::default();
            s.layer.n_rows = rows;
            s.layer.n_cols = 4 * rows;
            return Ok(s);
        }
        for &(form, _) in &PREPARATION_PRESETS {
            let (head, tail) = form.split_once("SIZE").expect("every form names its SIZE");
            let Some(size) = name.strip_prefix(head).and_then(|r| r.strip_suffix(tail)) else { continue };
            let Some(&(_, rows)) = PRESETS.iter().find(|(n, _)| n.strip_prefix("paper-") == Some(size)) else {
                continue;
            };
            let mut s = Scene::default();
            s.layer.n_rows = rows;
            s.layer.n_cols = 4 * rows;
            if tail == "-oblique" {
                s.preparation.kind = PreparationKind::ObliqueRain;
                s.preparation.vx_over_sqrt_gd = 1.0;
                return Ok(s);
            }
            if tail == "-compressed" {
                s.preparation.kind = PreparationKind::Compressed;
                return Ok(s);
            }
            if tail == "-sheared" {
                s.preparation.kind = PreparationKind::Sheared;
                s.preparation.shear_strain = PRESET_SHEAR_STRAIN;
                return Ok(s);
            }
            s.preparation.kind = PreparationKind::Crystal;
            s.layer.v0 = 0.0;
            let r = 0.5 * s.mean_diameter();
            if tail.contains("disordered") {
                s.grains.r_min = r * (1.0 - DISORDERED_POLYDISPERSITY);
                s.grains.r_max = r * (1.0 + DISORDERED_POLYDISPERSITY);
                s.preparation.vacancies = DISORDERED_VACANCIES;
            } else {
                (s.grains.r_min, s.grains.r_max) = (r, r);
            }
            if tail.ends_with("frictionless") {
                s.contact.mu = 0.0;
            }
            return Ok(s);
        }
        let names: Vec<&str> =
            PRESETS.iter().map(|(n, _)| *n).chain(PREPARATION_PRESETS.iter().map(|(n, _)| *n)).collect();
        Err(refuse(
            "preset",
            format!("unknown preset '{name}' (known: {}; SIZE one of 100, 400, 1600, 3600, 6400)", names.join(", ")),
        ))
    }

    /// Parses a TOML scene and checks its `version`, without [`Scene::validate`] (for tools
    /// that want to print or repair an impossible scene). Same one-line errors as
    /// [`Scene::from_toml`].
    pub fn parse_toml(text: &str) -> Result<Scene, SceneError> {
        let doc = toml::de::DeTable::parse(text).map_err(|e| match e.span() {
            Some(sp) => {
                let line = line_of(text, sp.start);
                let content = text.lines().nth(line - 1).unwrap_or("").trim();
                let mut shown: String = content.chars().take(60).collect();
                if shown.len() < content.len() {
                    shown.push_str("...");
                }
                refuse(&format!("line {line}"), format!("{} in `{shown}`", one_line(e.message())))
            }
            None => refuse("scene", one_line(e.message())),
        })?;
        check_known_keys(text, doc.get_ref(), &Scene::schema(), "")?;
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let msg = one_line(e.message());
            let located =
                e.span().and_then(|sp| key_at(doc.get_ref(), sp.start, "").map(|key| (key, line_of(text, sp.start))));
            match located {
                Some((key, line)) => refuse(&key, format!("{msg} (line {line})")),
                None => {
                    // `missing field `version``: the only field without a default.
                    let named = msg.strip_prefix("missing field `").and_then(|r| r.split('`').next());
                    match (named, e.span()) {
                        (Some("version"), _) => {
                            refuse("version", format!("missing: every scene starts with `version = {SCENE_VERSION}`"))
                        }
                        (Some(key), _) => refuse(key, msg.clone()),
                        (None, Some(sp)) => refuse(&format!("line {}", line_of(text, sp.start)), msg),
                        (None, None) => refuse("scene", msg),
                    }
                }
            }
        })?;
        if scene.version != SCENE_VERSION {
            return Err(refuse(
                "version",
                format!("scene version {} is not supported (this build reads {SCENE_VERSION})", scene.version),
            ));
        }
        Ok(scene)
    }

    /// Every key a scene file may hold, with its default value: the default scene as a TOML
    /// table, the `[preparation]` section included (it is left out of serialized rain scenes).
    pub fn schema() -> toml::Table {
        let mut schema = toml::Table::try_from(Scene::default()).expect("the default scene serializes to a TOML table");
        let mut prep =
            toml::Table::try_from(PreparationParams::default()).expect("the preparation serializes to a table");
        // Left out of a serialized scene at 0, but a key all the same.
        prep.insert("shear_strain".into(), toml::Value::Float(0.0));
        prep.insert("max_fall_speed".into(), toml::Value::Float(0.0));
        schema.insert("preparation".into(), toml::Value::Table(prep));
        if let Some(toml::Value::Table(e)) = schema.get_mut("equilibrium") {
            // Left out of a serialized scene when false.
            e.insert("static_solve_creep".into(), toml::Value::Boolean(false));
            e.insert("settle_kinetic_energy".into(), toml::Value::Float(SETTLE_KINETIC_ENERGY));
        }
        if let Some(toml::Value::Table(o)) = schema.get_mut("overload") {
            // Left out of a serialized scene at its default.
            o.insert("static_solve_kinetic_energy".into(), toml::Value::Float(RESPONSE_STATIC_SOLVE_KE));
            o.insert("time_step_factor".into(), toml::Value::Float(RESPONSE_TIME_STEP_FACTOR));
        }
        schema
    }

    /// The scene of a layer's response runs: the time step `overload.time_step_factor` times
    /// the layer's (`numerics.dt` times it when given, else `numerics.steps_per_contact`
    /// divided by it), and the step counts that belong to the response protocol,
    /// `overload.ramp_steps`, `equilibrium.check_interval` and `equilibrium.max_steps`,
    /// divided by it (rounded, at least 1) so that they last the same physical time; its own
    /// factor is 1, so taking it twice changes nothing, and so is its
    /// `equilibrium.settle_time_step_factor` (the deposition's). The scene itself at factor 1.
    /// The factor is [`Scene::response_time_step_factor`]: lowered where one pair's stability
    /// limit needs it.
    pub fn response_scene(&self) -> Scene {
        let f = self.response_time_step_factor();
        let mut s = self.clone();
        s.overload.time_step_factor = 1.0;
        if f == 1.0 {
            return s;
        }
        s.numerics = s.numerics.time_step_times(f);
        s.overload.ramp_steps = steps_at_factor(s.overload.ramp_steps, f);
        s.equilibrium.check_interval = steps_at_factor(s.equilibrium.check_interval, f);
        s.equilibrium.max_steps = steps_at_factor(s.equilibrium.max_steps, f);
        // A response run never settles at a coarser step of its own.
        s.equilibrium.settle_time_step_factor = 1.0;
        s
    }

    /// Mobile grains of the prepared layer: the `n_rows x n_cols` sites of the initial grid,
    /// less a crystal's `round(vacancies * n_rows * n_cols)` empty sites.
    pub fn n_mobile(&self) -> usize {
        self.layer.n_rows * self.layer.n_cols - self.vacant_sites()
    }

    /// Empty lattice sites of a crystal, `round(vacancies * n_rows * n_cols)`; 0 for the rains.
    pub fn vacant_sites(&self) -> usize {
        let sites = self.layer.n_rows.saturating_mul(self.layer.n_cols);
        match self.preparation.kind {
            PreparationKind::Crystal => ((self.preparation.vacancies * sites as f64).round() as usize).min(sites),
            _ => 0,
        }
    }

    /// The periodic width `W`: the explicit one, or the grid's `n_cols * 2 Rmax`.
    pub fn width(&self) -> f64 {
        if self.layer.width > 0.0 { self.layer.width } else { self.layer.n_cols as f64 * 2.0 * self.grains.r_max }
    }

    /// Mean grain mass `<m> = rho pi <r^2>` for radii uniform in `[Rmin, Rmax]`.
    pub fn mean_mass(&self) -> f64 {
        let (a, b) = (self.grains.r_min, self.grains.r_max);
        let mean_r2 = (a * a + a * b + b * b) / 3.0;
        self.grains.density * std::f64::consts::PI * mean_r2
    }

    /// Mean diameter `<D> = Rmin + Rmax`.
    pub fn mean_diameter(&self) -> f64 {
        self.grains.r_min + self.grains.r_max
    }

    /// Mean grain weight `<m> g` (the unit of `F0`).
    pub fn mean_weight(&self) -> f64 {
        self.mean_mass() * self.gravity.g
    }
}
