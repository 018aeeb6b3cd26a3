//! The engine: everything inside one step, sealed behind [`World`].
//!
//! Owns the structure-of-arrays grains with stable tags and the one [`grains::Permutation`]
//! (Morton re-sorts), cell binning and the Verlet list with its skin, the contact law and the
//! pair histories (hashed by tag at rebuilds, parallel to the list in the hot loop), the SIMD
//! kernels and their scalar reference, the force accumulators, the integrator and the time
//! step, and the 2-thread crew. Knows nothing of scene files, criteria, stresses or outputs:
//! its inputs are [`Dynamics`] and grain records; everything outside reads the state through
//! [`World`]'s accessors and changes it through its few named mutators.
//!
//! The public API is re-exported here; files inside the engine import from the file that
//! defines an item, never through this module (which keeps the file graph acyclic).

pub mod any_world;
pub mod contact;
pub mod force;
pub mod grains;
pub mod integrate;
pub mod neighbors;
pub mod network_modes;
pub mod reshape;
pub mod snapshot;
pub mod team;
pub mod time_step;
pub mod world;

pub use any_world::{AnyWorld, WorldKind};
pub use contact::history::pair_key;
pub use contact::law::{ContactLaw, PairForce};
pub use contact::{Contact, Friction, Frictional, Frictionless};
pub use force::kernel::KernelCounts;
pub use grains::{GrainRecord, Grains, Tag};
pub use neighbors::wrap_delta;
pub use network_modes::NetworkModes;
pub use reshape::BadReplacement;
pub use snapshot::{BadState, WorldState};
pub use time_step::{ModeInputs, StepRequest, TimeStep, UnstableStep, damped_step_limit};
pub use world::{Counters, Dynamics, Loads, MemoryUse, World};
