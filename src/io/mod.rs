//! Files: checkpoints, grain and contact tables, run summaries; every write is atomic.

pub mod atomic;
pub mod checkpoint;
pub mod contact_table;
pub mod grain_table;
pub mod summary;
