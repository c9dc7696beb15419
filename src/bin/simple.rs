//! `simple`: the command-line tool of simple-bimanual. This file only parses flags and
//! dispatches to `simple_bimanual::app`.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use simple_bimanual::app::{self, CliError};
use simple_bimanual::scene::Side;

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
    /// Forward kinematics of one arm: prints JSON {"base": {...}, "world": {...}}, each with
    /// the `flange` and `ee` (tool centre point) frames as `pos` [x, y, z] in m and `quat`
    /// [w, x, y, z]. `base` is in the arm's base frame (link 0), `world` in the world frame.
    Fk {
        /// The scene file, e.g. models/dual_panda.xml.
        scene: PathBuf,
        /// Which arm: left (on -y) or right (on +y).
        #[arg(long, value_parser = parse_side)]
        arm: Side,
        /// Seven joint angles in rad, comma-separated, within the joint limits,
        /// e.g. 0,-0.785,0,-2.356,0,1.571,0.785.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
    },
    /// Print JSON with each arm's total mass (kg), joint ranges (rad) and torque limits (Nm),
    /// and the scene's free objects and target poses.
    Info {
        /// The scene file.
        scene: PathBuf,
    },
    /// Regenerate the committed MJCF scenes (dual_panda, crate, crate_high, handover) from
    /// the Panda parameters in src/scene/. Each file is checked to load, then written
    /// atomically.
    Generate {
        /// Output folder.
        #[arg(long, default_value = "models")]
        out: PathBuf,
    },
}

fn parse_side(s: &str) -> Result<Side, String> {
    s.parse()
}

fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Model(ModelCommand::Check { file }) => app::model_cmd::check(&file),
        Command::Model(ModelCommand::Fk { scene, arm, q }) => app::model_cmd::fk(&scene, arm, &q),
        Command::Model(ModelCommand::Info { scene }) => app::model_cmd::info(&scene),
        Command::Model(ModelCommand::Generate { out }) => app::model_cmd::generate(&out),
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
