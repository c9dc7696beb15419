//! Experiments: the checks and paper reproductions, and their tidy CSV and manifest output.

pub mod bimanual;
pub mod controller_checks;
pub mod output;
pub mod parallel;
pub mod plot;
pub mod reproduce;
pub mod rollouts;
pub mod seed;
pub mod vector_fields;

pub use output::{write_manifest, CsvTable};
