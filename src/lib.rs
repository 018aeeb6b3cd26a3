//! granresp: stress response functions of static 2D frictional granular layers
//! (Atman & Claudin), by discrete-element dynamics.
//!
//! Data flow: [`scene`] -> [`protocol::prepare`] -> [`engine::World`] stepped to equilibrium
//! ([`protocol::run_to_equilibrium`]) -> checkpoint ([`io::checkpoint`]) -> responses
//! ([`response`]) -> files ([`io`]). [`study`] runs whole jobs (deposit, respond, sweep, ...)
//! as one call each; `examples/study.rs` shows one without the binary.

pub mod bench;
pub mod contact;
pub mod elastic;
pub mod engine;
pub mod force;
pub mod grains;
pub mod integrate;
pub mod io;
pub mod kernel;
pub mod lanes;
pub mod layer;
pub mod neighbors;
pub mod protocol;
pub mod response;
pub mod scene;
pub mod statics;
pub mod stress;
pub mod study;
pub mod team;
