//! Responses to a localized overload (SPEC sections 5 and 7): overload points, the load and
//! relax protocol, line-probe profiles of unloaded, loaded and response, and ensembles.
//!
//! This folder owns the response measurements and returns them as values; it may not print or
//! write files (the files are [`crate::io`]'s, whole runs [`crate::study`]'s).

pub mod convergence;
pub mod ensemble;
pub mod linear;
pub mod overload;
pub mod report;
pub mod study;
pub mod surface;
pub mod validity;
