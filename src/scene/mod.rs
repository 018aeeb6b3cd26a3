//! The scene: every physical and numerical parameter of a run (SPEC sections 1-5) as a
//! versioned TOML document ([`format`]), its commented printer ([`commented`]), and the
//! validation ([`validate`]) that turns it into typed [`Params`] (the engine's
//! [`crate::engine::Dynamics`] with the time step chosen once) or refuses it with a one-line
//! error naming the key. Runs nothing.
//!
//! Units are those of SPEC section 1: lengths in mean diameters `<D>` (with the default
//! radii), areal density `rho`, gravity `g`; forces in the same units (`<m> g = 7 pi/27`).

pub mod commented;
pub mod format;
pub mod units;
pub mod validate;

pub use format::{
    ContactParams, EquilibriumParams, GrainParams, GravityParams, LayerParams, NumericsParams, OverloadParams,
    PREPARATION_PRESETS, PRESETS, PreparationKind, PreparationParams, SCENE_VERSION, Scene, SceneError,
    steps_at_factor,
};
pub use units::Units;
pub use validate::Params;
