//! Why a batch could not go on ([`EngineError`]), and how a unit's failure is classified: a
//! full disk, a diverged simulation, or anything else, with its chain of causes.

use std::path::{Path, PathBuf};

use super::super::study::StudyError;
use crate::io::IoError;

/// Why a batch run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A file or folder could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// `--resume` into a folder made with another plan.
    #[error(
        "{dir} was made with another plan; resume with the same arguments, or use another --out"
    )]
    OtherPlan {
        /// The folder.
        dir: PathBuf,
    },
    /// A folder that holds another batch, written over without `--resume`.
    #[error(
        "{dir} holds another batch's fragments; give --resume to continue it, or use another --out"
    )]
    Occupied {
        /// The folder.
        dir: PathBuf,
    },
    /// A shard folder's plan cannot be read.
    #[error("{path}: {source}")]
    BadPlan {
        /// plan.json.
        path: PathBuf,
        /// What serde said.
        #[source]
        source: serde_json::Error,
    },
    /// Merged shard folders of different plans.
    #[error("{dir} was made with another plan than the first folder")]
    MixedPlans {
        /// The odd folder.
        dir: PathBuf,
    },
    /// `simple merge` with no folder.
    #[error("give at least one folder to merge")]
    NothingToMerge,
    /// Units missing from every merged folder.
    #[error("{count} units are in none of the folders, e.g. {example}")]
    MissingUnits {
        /// How many.
        count: usize,
        /// The first one, label/unit.
        example: String,
    },
    /// A unit of a study run whole failed.
    #[error("{study}/{unit}: {source}")]
    Unit {
        /// The study.
        study: &'static str,
        /// The unit.
        unit: String,
        /// Why.
        #[source]
        source: Box<StudyError>,
    },
    /// A study could not be finished from its fragments.
    #[error("{study}: {source}")]
    Finish {
        /// The study.
        study: String,
        /// Why.
        #[source]
        source: Box<StudyError>,
    },
    /// The output's filesystem is full (or over quota): the run stopped starting units.
    #[error(
        "{dir}: no space left on its filesystem; the batch stopped, every finished unit is kept \
         whole and no partial file is left: free space, then rerun with --resume"
    )]
    DiskFull {
        /// The output folder.
        dir: PathBuf,
        /// The write that failed.
        #[source]
        source: IoError,
    },
}

impl EngineError {
    /// This error, or [`EngineError::DiskFull`] for `out` if it comes from a full filesystem.
    pub fn or_disk_full(self, out: &Path) -> EngineError {
        let full = match &self {
            EngineError::Io(e) => storage_full(e),
            EngineError::Finish { source, .. } => {
                matches!(&**source, StudyError::Io(e) if storage_full(e))
            }
            _ => false,
        };
        if !full {
            return self;
        }
        match self {
            EngineError::Io(source) => EngineError::DiskFull {
                dir: out.to_owned(),
                source,
            },
            EngineError::Finish { source, study } => match *source {
                StudyError::Io(source) => EngineError::DiskFull {
                    dir: out.to_owned(),
                    source,
                },
                other => EngineError::Finish {
                    study,
                    source: Box::new(other),
                },
            },
            other => other,
        }
    }
}

/// Whether a write failed because the filesystem is full or the quota is used up.
pub fn storage_full(e: &IoError) -> bool {
    use std::io::ErrorKind;
    // ENOSPC and EDQUOT on Linux, for kernels or wrappers that do not map them.
    matches!(
        e.source.kind(),
        ErrorKind::StorageFull | ErrorKind::QuotaExceeded
    ) || matches!(e.source.raw_os_error(), Some(28 | 122))
}

/// Whether a unit failed because its simulation diverged (MuJoCo reported instability).
pub fn diverged(e: &StudyError) -> bool {
    e.diverged()
}

/// An error and the causes it does not already say, joined by ": ".
pub(super) fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let t = s.to_string();
        if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
        source = s.source();
    }
    text
}
