//! granresp: stress response functions of static 2D frictional granular layers (Atman &
//! Claudin), by discrete-element dynamics.
//!
//! Data flows one way, down the folders: [`scene`] (the file format) validates into
//! [`scene::Params`]; the [`engine`] steps a [`engine::World`]; the [`protocol`] prepares and
//! deposits a [`protocol::Layer`] until static; [`stress`] measures line probes, coarse-grained
//! fields and the stiffness matrix of a static state; [`response`] runs overloads, the linear
//! method, validity tests and ensembles; [`elastic`] solves elastic layers; [`io`] writes and
//! reads every file; [`study`] runs whole jobs (deposit, respond, sweep, ...) as one call
//! each (`examples/study.rs` shows one without the binary); [`bench`] times the kernels.

#![warn(missing_docs)]

pub mod bench;
pub mod cpu;
pub mod elastic;
pub mod engine;
pub mod io;
pub mod process;
pub mod protocol;
pub mod response;
pub mod scene;
pub mod stress;
pub mod study;
