//! The compile-time friction switch: a frictionless scene carries no history and integrates
//! no rotation, with no runtime flag in the hot loop.

/// Compile-time switch: a frictionless scene carries no history and integrates no rotation.
pub trait Friction: Copy + Send + Sync + 'static {
    /// True when tangential forces, histories and rotations are active.
    const ON: bool;
    /// Name in run reports.
    const NAME: &'static str;
}

/// Coulomb friction, tangential springs with history, rotations.
#[derive(Clone, Copy, Debug)]
pub struct Frictional;
/// Normal forces only: no pair table, no rotation.
#[derive(Clone, Copy, Debug)]
pub struct Frictionless;

impl Friction for Frictional {
    const ON: bool = true;
    const NAME: &'static str = "frictional (normal + tangential + Coulomb, rotations, pair history)";
}
impl Friction for Frictionless {
    const ON: bool = false;
    const NAME: &'static str = "frictionless (normal forces only, no rotation, no pair history)";
}
