//! Files: checkpoints, the CSV tables (one serde row type each, [`table`]), the sweep file, run
//! summaries and figures; every write is atomic. Nothing here computes physics.

pub mod atomic;
pub mod checkpoint;
pub mod contact_table;
pub mod ensemble_table;
pub mod figures;
pub mod grain_table;
pub mod out_lock;
pub mod partial;
pub mod points_table;
pub mod provenance;
pub mod run_log;
pub mod study_file;
pub mod study_tables;
pub mod summary;
pub mod sweep_file;
pub mod table;
