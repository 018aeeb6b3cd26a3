//! Stress measurements on static layers: line probes (SPEC section 6).

pub mod probe;
