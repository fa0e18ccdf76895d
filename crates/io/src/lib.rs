//! axonjam file formats and run directories.
pub mod checkpoint;
pub mod config;
pub mod gsd;
pub mod lock;
pub mod results;
pub mod run_dir;
pub mod slurm;
pub mod state_json;
pub mod sweep;
pub mod vtk;
