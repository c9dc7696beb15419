//! The command line, top floor: what the `simple` tool and the study binaries do. Each
//! command is two levels, as in ripgrep: clap parses flags into plain values ([`cli`]), one
//! validation step turns them into the typed inputs the library takes (with the shared
//! validators of [`validate`]), then the command runs. The binaries only call in here.

pub mod bimanual_cmd;
pub mod cli;
pub mod export_cmd;
pub mod model_cmd;
pub mod render_cmd;
pub mod reproduce_cmd;
pub mod run_cmd;
pub mod session_args;
pub mod session_cmd;
pub mod studio;
pub mod sweep_cmd;
pub mod validate;

use std::fmt;
use std::path::PathBuf;

pub use validate::ArgError;

/// Exit code for bad input: a malformed file, an unknown name, an invalid argument.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code for an internal failure (a bug or an unexpected engine error, a full disk).
pub const EXIT_FAILURE: u8 = 1;
/// Exit code for a batch that finished with some units failed (a diverging simulation, a
/// task error): every other unit's results are written, `failures.csv` lists the failed
/// ones, and `--resume` reruns only them.
pub const EXIT_INCOMPLETE: u8 = 3;

/// A failed command: the error to print (with its chain of causes) and the exit code.
#[derive(Debug)]
pub struct CliError {
    /// 2 for bad input (arguments, files, models), 1 for a failure of the tool itself, 3 for
    /// a batch with failed units.
    pub code: u8,
    /// What went wrong.
    pub error: Box<dyn std::error::Error + Send + Sync>,
}

impl CliError {
    /// Bad input: exit code 2.
    pub fn bad_input(error: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> CliError {
        CliError {
            code: EXIT_BAD_INPUT,
            error: error.into(),
        }
    }

    /// A batch with failed units: exit code 3.
    pub fn incomplete(error: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> CliError {
        CliError {
            code: EXIT_INCOMPLETE,
            error: error.into(),
        }
    }

    /// A failure of the tool: exit code 1.
    pub fn failure(error: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> CliError {
        CliError {
            code: EXIT_FAILURE,
            error: error.into(),
        }
    }
}

impl From<ArgError> for CliError {
    fn from(e: ArgError) -> CliError {
        CliError::bad_input(e)
    }
}

impl From<crate::mujoco::MjError> for CliError {
    /// A model that does not load or is refused by the MJCF caps, an unknown name or input
    /// MuJoCo cannot take (a path that is not UTF-8) is bad input; a library of the wrong version or an engine failure while
    /// running is the tool's.
    fn from(e: crate::mujoco::MjError) -> CliError {
        use crate::mujoco::MjError;
        match e {
            MjError::Load { .. }
            | MjError::Refused { .. }
            | MjError::UnknownName { .. }
            | MjError::InvalidInput(_) => CliError::bad_input(e),
            other => CliError::failure(other),
        }
    }
}

impl From<crate::execution::SessionError> for CliError {
    /// A scene without the arms, a demonstration that cannot make a policy or a missing
    /// object is bad input; an engine failure is the tool's.
    fn from(e: crate::execution::SessionError) -> CliError {
        use crate::execution::SessionError;
        use crate::robot::RobotError;
        match e {
            SessionError::Robot(RobotError::Engine(_)) => CliError::failure(e),
            other => CliError::bad_input(other),
        }
    }
}

impl From<crate::policy::DemoError> for CliError {
    fn from(e: crate::policy::DemoError) -> CliError {
        CliError::bad_input(e)
    }
}

impl From<crate::experiment::engine::EngineError> for CliError {
    /// A folder of another plan, missing shards or an unwritable folder are the user's; a
    /// study or unit that fails is the tool's.
    fn from(e: crate::experiment::engine::EngineError) -> CliError {
        use crate::experiment::engine::EngineError;
        match e {
            EngineError::Finish { .. }
            | EngineError::Unit { .. }
            | EngineError::DiskFull { .. } => CliError::failure(e),
            other => CliError::bad_input(other),
        }
    }
}

impl fmt::Display for CliError {
    /// The error, then each cause that adds to it, separated by ": ".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.error)?;
        let mut shown = self.error.to_string();
        let mut source = self.error.source();
        while let Some(s) = source {
            let text = s.to_string();
            if !shown.contains(&text) {
                write!(f, ": {text}")?;
                shown.push_str(&text);
            }
            source = s.source();
        }
        Ok(())
    }
}

impl std::error::Error for CliError {}

/// Checks that the folder `dir` can be created and written before any work starts (exit code
/// 2 otherwise).
pub(crate) fn check_writable(dir: &std::path::Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .and_then(|()| {
            let probe = dir.join(format!(".write-test-{}", std::process::id()));
            std::fs::write(&probe, b"")?;
            std::fs::remove_file(&probe)
        })
        .map_err(|source| {
            CliError::bad_input(ArgError::NotWritable {
                dir: dir.to_owned(),
                source,
            })
        })
}

/// Prints a command's result and turns it into the process's exit code.
pub fn exit(result: Result<String, CliError>) -> std::process::ExitCode {
    match result {
        Ok(output) => {
            print!("{output}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(e.code)
        }
    }
}

/// The folder that holds `out`.
pub(crate) fn parent_of(out: &std::path::Path) -> PathBuf {
    out.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), std::path::Path::to_owned)
}
