//! The study's files: stub.

use std::path::Path;

use super::{OperatorOutcome, UserTeleopConfig};
use crate::experiment::study::{StudyError, StudySummary};

/// A paired t-test's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedT {
    /// t.
    pub t: f64,
}

/// Paired t-test.
pub fn paired_t_test(_a: &[f64], _b: &[f64]) -> Option<PairedT> {
    None
}

/// Writes the files.
pub fn write(
    _config: &UserTeleopConfig,
    _outcomes: &[OperatorOutcome],
    _dir: &Path,
) -> Result<StudySummary, StudyError> {
    Ok(StudySummary::default())
}
