//! The protocol: preparation of a layer, the deposition's run to equilibrium (the five
//! criteria, blow-up detection), the static solve that ends relaxations, and the layer that
//! checkpoints store. Reads the engine only through `World`'s accessors and mutators.

pub mod compress;
pub mod criteria;
pub mod crystal;
pub mod draws;
pub mod equilibrate;
pub mod fall;
pub mod grain_check;
pub mod layer;
pub mod prepare;
pub mod shear;
pub mod statics;

pub use criteria::{Criteria, EquilibriumMonitor, Tolerances};
pub use equilibrate::{
    Advance, Outcome, RunError, RunState, SaveRun, Status, run_to_equilibrium, run_to_equilibrium_observed,
};
pub use layer::Layer;
pub use prepare::{prepare, realization_rng};
