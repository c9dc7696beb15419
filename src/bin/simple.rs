//! `simple`: the command-line tool of simple-bimanual. This file only parses flags and
//! dispatches to `simple_bimanual::app`.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use simple_bimanual::app::{self, CliError};

/// SIMPLe (Safe Interactive Movement Primitives Learning) for dual-arm Panda robots, simulated
/// in MuJoCo 2.2.2.
///
/// Exit codes: 0 on success, 2 for bad input (arguments, files, models), 1 for other failures.
#[derive(Parser, Debug)]
#[command(name = "simple", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Inspect MJCF models: load, summarise, forward kinematics.
    #[command(subcommand)]
    Model(ModelCommand),
}

#[derive(Subcommand, Debug)]
enum ModelCommand {
    /// Load a model and print a one-screen summary: sizes (nq, nv, nu, nbody), time step,
    /// integrator, and the arms found by their name prefix (left_, right_).
    ///
    /// A file that does not load exits with code 2 and MuJoCo's message, which names the line.
    Check {
        /// The MJCF file to load.
        file: PathBuf,
    },
}

fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Model(ModelCommand::Check { file }) => app::model_cmd::check(&file),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(output) => {
            print!("{output}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.code)
        }
    }
}
