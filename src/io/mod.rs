//! Files: checkpoints, the CSV tables (one serde row type each, [`table`]), the sweep file, run
//! summaries and figures; every write is atomic. Nothing here computes physics.

pub mod append_log;
pub mod atomic;
pub mod checkpoint;
pub mod contact_table;
pub mod dump;
pub mod ensemble_table;
pub mod figures;
pub mod frame;
pub mod grain_table;
pub mod input_file;
pub mod lammps;
pub mod out_lock;
pub mod output_set;
pub mod partial;
pub mod points_table;
pub mod provenance;
pub mod run_log;
pub mod study_file;
pub mod study_tables;
pub mod summary;
pub mod sweep_file;
pub mod table;
pub mod vtk;
pub mod xyz;
