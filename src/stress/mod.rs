//! Measurements on static layers: the layer's thickness, line probes (SPEC section 6), the
//! response profiles at the probe depths and their grid, the probe operator, coarse-grained
//! fields, the contact fabric, and the contact-network stiffness matrix. Reads the engine's state only; knows
//! nothing of overloads, protocols or ensembles.

pub mod coarse;
pub mod fabric;
pub mod forces;
pub mod geometry;
pub mod operator;
pub mod probe;
pub mod profiles;
pub mod stiffness;
