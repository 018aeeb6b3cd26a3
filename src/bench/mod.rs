//! Benchmarks as library code, shared by `granresp bench` and the criterion benches in
//! `benches/`: [`layers`] holds the dense static layers and the operations timed on them,
//! [`harness`] the timing loops, statistics, table rows and report of `granresp bench`,
//! [`history`] the benchmark history file (`--record`) and its plot, [`round_trip`] the
//! distance between the cores that the two-thread runs depend on.
//! Nothing here prints; nothing outside benchmarks uses it.

pub mod harness;
pub mod history;
pub mod layers;
pub mod round_trip;
