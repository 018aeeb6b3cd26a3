//! Stress measurements on static layers: line probes (SPEC section 6).

pub mod coarse;
pub mod operator;
pub mod probe;
pub mod stiffness;
