//! The crate's top-level error: MuJoCo failures and I/O failures with the path involved.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Mujoco(#[from] crate::mujoco::MjError),
    /// The scene lacks part of an arm (bad input).
    #[error(transparent)]
    MissingArmPart(#[from] crate::robot::MissingArmPart),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("invalid input: {0}")]
    Input(String),
}

impl From<crate::robot::RobotError> for Error {
    fn from(e: crate::robot::RobotError) -> Error {
        match e {
            crate::robot::RobotError::MissingArmPart(m) => Error::MissingArmPart(m),
            crate::robot::RobotError::Engine(m) => Error::Mujoco(m),
        }
    }
}

impl Error {
    /// Whether the error is the user's input (exit code 2) rather than a failure of the tool.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Error::Input(_) | Error::MissingArmPart(_))
    }

    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io {
            path: path.to_owned(),
            source,
        }
    }
}
