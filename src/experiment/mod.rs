//! Experiments: the checks and paper reproductions, and their tidy CSV and manifest output.

pub mod controller_checks;
pub mod output;

pub use output::{write_manifest, CsvTable};
