//! What the `simple` command-line tool does, one function per subcommand. The binary in
//! `src/bin/simple.rs` only parses flags and dispatches here, so each command can be tested.

pub mod bimanual_cmd;
pub mod json;
pub mod model_cmd;
pub mod reproduce_cmd;
pub mod session_cmd;

use std::fmt;

/// A failed command: the message to print and the process exit code.
#[derive(Debug)]
pub struct CliError {
    /// 2 for bad input (arguments, files, models), 1 for a failure of the tool itself.
    pub code: u8,
    pub message: String,
}

/// Exit code for bad input: a malformed file, an unknown name, an invalid argument.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for an internal failure (a bug or an unexpected engine error).
pub const EXIT_FAILURE: u8 = 1;

impl CliError {
    pub fn bad_input(message: impl Into<String>) -> CliError {
        CliError {
            code: EXIT_BAD_INPUT,
            message: message.into(),
        }
    }

    pub fn failure(message: impl Into<String>) -> CliError {
        CliError {
            code: EXIT_FAILURE,
            message: message.into(),
        }
    }
}

impl From<crate::Error> for CliError {
    /// Bad input (a scene without the arms, a malformed file) exits 2, anything else 1.
    fn from(e: crate::Error) -> CliError {
        if e.is_bad_input() {
            CliError::bad_input(e.to_string())
        } else {
            CliError::failure(e.to_string())
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}

/// Checks that the folder `dir` can be created and written before any work starts (exit code 2
/// otherwise).
pub(crate) fn check_writable(dir: &std::path::Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .and_then(|()| {
            let probe = dir.join(format!(".write-test-{}", std::process::id()));
            std::fs::write(&probe, b"")?;
            std::fs::remove_file(&probe)
        })
        .map_err(|e| CliError::bad_input(format!("cannot write into {}: {e}", dir.display())))
}
