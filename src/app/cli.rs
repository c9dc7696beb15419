//! The `simple` command line: the clap tree (plain values), each command's validation into
//! typed inputs, and the dispatch. `src/bin/simple.rs` only calls [`main`].

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use super::reproduce_cmd::ReproduceInputs;
use super::run_cmd::{ConfigArgs, RunInputs};
use super::session_cmd::{
    ActionArg, CorrectFlags, CorrectInputs, DemoArg, ExecuteInputs, RunFolderArgs, SessionArgs,
    TeachInputs,
};
use super::{validate, CliError};
use crate::experiment::engine::Shard;
use crate::experiment::parallel::default_jobs;
use crate::experiment::Plan;
use crate::robot::Side;

/// SIMPLe (Safe Interactive Movement Primitives Learning) for dual-arm Panda robots, simulated
/// in MuJoCo 2.2.2.
///
/// Exit codes: 0 on success, 2 for bad input (arguments, files, models), 3 when a batch
/// (`reproduce`, `sweep`) finished with some units failed (listed in OUT/failures.csv; the
/// rest is written; `--resume` reruns only the failed ones), 130 when interrupted, 1 for
/// other failures (a full disk among them).
#[derive(Parser, Debug)]
#[command(name = "simple", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The top-level subcommands of `simple`.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Inspect MJCF models: load, summarise, forward kinematics.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Reproduce every experiment into OUT (default: results/): controller_checks,
    /// vector_fields (paper Figs. 3, 5), rollouts (Fig. 6), and the three dual-arm experiments
    /// of §V, crate_async (Fig. 7), crate_sync (Fig. 8) and handover (Fig. 9), and the
    /// simulated-person proxies of the two user studies, user_teleop (§V-D) and
    /// user_corrections (§V-E), each with CSV, figures and manifest.json, and lerobot
    /// (crate_sync's executions as a LeRobotDataset v3.0, the example `simple export
    /// lerobot` writes), plus OUT/README.md. Units of work run in parallel and write their
    /// fragments atomically into OUT/.units, so the bytes do not depend on --jobs, a killed run
    /// can be resumed, and shards can be merged. Timings go to OUT/run.log. On SIGINT, SIGTERM
    /// or SIGHUP it stops at once, keeps the finished units for --resume and exits with 130.
    Reproduce {
        /// Reduced sizes that finish in a minute or two (40 rollouts per variant, a coarse
        /// grid, one trial of two executions per dual-arm experiment).
        #[arg(long)]
        quick: bool,
        /// Rate of the dual-arm experiments' time series, Hz: decimated so that the committed
        /// results stay small (the experiment binaries log at 50 Hz).
        #[arg(long, default_value_t = 10.0, value_parser = validate::rate_hz)]
        log_rate: f64,
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Worker threads (results do not depend on it).
        #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
        jobs: u64,
        /// Seed of every random draw (each unit draws from its own stream).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run only the units whose fragments are missing (after an interrupted run).
        #[arg(long)]
        resume: bool,
        /// Run only shard K of N (units k with k mod N = K), e.g. 0/4; join with `simple merge`.
        #[arg(long, value_parser = validate::shard)]
        shard: Option<Shard>,
    },
    /// Run one study with its whole configuration open: the paper's defaults (or --quick
    /// sizes), then configuration files (--config: TOML, or the manifest.json of an earlier
    /// run, which reruns it byte for byte), then --set KEY.PATH=VALUE overrides, later winning.
    /// An unknown key or a value of the wrong type exits 2 naming the key, where it was given
    /// and the nearest valid key. --print-config shows every key with its value. Writes
    /// OUT (default results/STUDY) as a whole: the study's CSV, figures and manifest.json.
    /// Studies: controller_checks, vector_fields, rollouts, crate_async, crate_sync, handover,
    /// user_teleop, user_corrections, lerobot.
    Run {
        /// The study.
        study: String,
        /// Start from the reduced sizes of `simple reproduce --quick`.
        #[arg(long)]
        quick: bool,
        /// Output folder [default: results/STUDY].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (results do not depend on it).
        #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
        jobs: u64,
        /// --config, --set, --print-config.
        #[command(flatten)]
        config: ConfigArgs,
    },
    /// Run a study over a grid of configuration values × seeds as one deterministic batch
    /// (the engine of `simple reproduce`: bytes independent of --jobs and of sharding,
    /// --resume after a kill, --shard K/N with `simple merge`). The spec (TOML) names the
    /// study, its seeds, a `[base]` configuration, `[grid]` axes (Cartesian product) and `[zip]`
    /// axes (paired lists) over any configuration keys. Writes OUT/runs.csv (one row per
    /// execution, rollout or check: variant, every swept key, seed, trial, metrics),
    /// variants.csv (n, mean, sd and a 95 % Student-t interval per metric; rates with Wilson
    /// intervals), a figure per headline metric (with two dimensions, a grid of two axes or one grid axis beside zipped ones, also a heat map `<metric>_map` of each rate with its Wilson interval per cell), manifest.json (the spec and every run's
    /// resolved configuration) and README.md. A bad spec exits 2 and writes nothing.
    Sweep {
        /// The spec file, e.g. experiments/sweeps/ablation_2d.toml.
        spec: PathBuf,
        /// Output folder [default: results/sweeps/SPEC_NAME].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (results do not depend on it).
        #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
        jobs: u64,
        /// Run only the units whose fragments are missing (after an interrupted run).
        #[arg(long)]
        resume: bool,
        /// Run only shard K of N; join with `simple merge`.
        #[arg(long, value_parser = validate::shard)]
        shard: Option<Shard>,
    },
    /// Join the fragments of shard folders (of `simple reproduce` or of `simple sweep`) into
    /// OUT and write every file, byte for byte those of the full run.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Check the safety bounds of every logged run below the folders (default: results/):
    /// reads every safety.csv (the peaks of each run and arm over every 1 kHz control
    /// cycle, written by the studies and `simple execute`) and checks commanded torques within
    /// the Panda's limits, torque rate ≤ 1 Nm/ms, end-effector speed ≤ 1.1 v_max and the
    /// impedance law's force ≤ 1.1 F_max outside the teacher's pushes. Prints the worst value
    /// of each and every run over a bound; exits 1 if any is, 2 if a file is malformed or
    /// there is none.
    CheckSafety {
        /// Result or run folders.
        #[arg(default_value = "results")]
        dirs: Vec<PathBuf>,
    },
    /// Kinesthetic teaching: the simulated teacher drags one arm (in teaching mode) along
    /// waypoints; the recording at --rate is written as the demonstration (our CSV, or the
    /// authors' .npz if OUT ends in .npz). Positions are in the arm's base frame.
    Teach {
        /// The scene, e.g. models/dual_panda.xml.
        scene: PathBuf,
        /// The arm to teach: left or right.
        #[arg(long, value_parser = validate::side)]
        arm: Side,
        /// Waypoints CSV: columns x_m, y_m, z_m in the arm's base frame (m), optionally qw,
        /// qx, qy, qz for the orientation the hand holds there.
        #[arg(long)]
        path: PathBuf,
        /// Seed of the teacher's per-trial variation (speed ±10 %, tremor phase).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Recording rate, Hz.
        #[arg(long, default_value_t = 30.0, value_parser = validate::rate_hz)]
        rate: f64,
        /// Output demonstration file (.csv or .npz).
        #[arg(long)]
        out: PathBuf,
        /// Also write the whole session as a run folder DIR: trajectory.csv, qpos.csv,
        /// safety.csv and manifest.json (the scene, kind, flags and parameters), which
        /// `simple render` replays and `simple export lerobot` exports.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Rate of the run folder's trajectory.csv and qpos.csv, Hz; 1000 logs every control
        /// step (`simple export lerobot` needs at least its --fps).
        #[arg(long, default_value_t = 50.0, value_parser = validate::rate_hz)]
        log_rate: f64,
    },
    /// Execute demonstrations with the SIMPLe policy (pose + time-belief GGP at --rate,
    /// impedance control at 1 kHz), each arm from its demonstration's start pose. Writes
    /// OUT/trajectory.csv (per arm at --log-rate: pose, attractor, stiffness, σ, β, time belief,
    /// external force, gripper, phase; world frame, units in the header), OUT/qpos.csv (the
    /// scene's joint positions at the same instants, for `simple render OUT`), OUT/executed.csv
    /// and OUT/manifest.json.
    Execute {
        /// The scene, e.g. models/dual_panda.xml.
        scene: PathBuf,
        /// ARM=FILE, once per arm: our CSV or an authors' .npz (dual files give both arms).
        #[arg(long = "demo", required = true)]
        demos: Vec<DemoArg>,
        /// Sample rate of .npz files and policy rate, Hz.
        #[arg(long, default_value_t = 30.0, value_parser = validate::rate_hz)]
        rate: f64,
        /// Couple the two arms with the paper's spring–damper (eq. 16–17).
        #[arg(long)]
        coupled: bool,
        /// Rate of trajectory.csv, Hz; 1000 logs every control step.
        #[arg(long, default_value_t = 50.0, value_parser = validate::rate_hz)]
        log_rate: f64,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Active teaching: execute while the teacher pushes or holds an arm, and write what the
    /// arms did as the new demonstration (our CSV, or .npz).
    Correct {
        /// The scene.
        scene: PathBuf,
        /// ARM=FILE, once per arm.
        #[arg(long = "demo", required = true)]
        demos: Vec<DemoArg>,
        /// ARM:START:END:FX,FY,FZ — push the arm between START and END (s of execution) with
        /// this force (N, world frame; at most the hand's 50 N), ramped in and out over up to
        /// 0.5 s. Against the arm's 600 N/m, 18 N moves it about 3 cm; a much stronger steady
        /// push runs away once σ lowers the stiffness (eq. 15).
        #[arg(long = "push")]
        pushes: Vec<ActionArg>,
        /// ARM:START:END — hold the arm still between START and END (s).
        #[arg(long = "hold")]
        holds: Vec<ActionArg>,
        /// Seed of the teacher's variation.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Sample rate of .npz files and policy rate, Hz.
        #[arg(long, default_value_t = 30.0, value_parser = validate::rate_hz)]
        rate: f64,
        /// Couple the two arms (eq. 16–17).
        #[arg(long)]
        coupled: bool,
        /// Output demonstration file.
        #[arg(long)]
        out: PathBuf,
        /// Also write the whole session as a run folder DIR: trajectory.csv, qpos.csv,
        /// safety.csv and manifest.json (the scene, kind, flags and parameters), which
        /// `simple render` replays and `simple export lerobot` exports.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Rate of the run folder's trajectory.csv and qpos.csv, Hz; 1000 logs every control
        /// step (`simple export lerobot` needs at least its --fps).
        #[arg(long, default_value_t = 50.0, value_parser = validate::rate_hz)]
        log_rate: f64,
    },
    /// Render a logged run into an MP4 (H.264 through Debian's ffmpeg) and/or PNG frames: the
    /// run's joint positions replayed in its scene from a named camera, with an overlay of the
    /// time, the phase and, per arm, the stiffness and σ as bars and the external force. RUN_DIR
    /// is a `simple execute` output folder or a dual-arm study's `trial_0/runs/RUN` folder
    /// (trajectory.csv, qpos.csv and manifest.json, which names the scene). Renders headless
    /// (EGL); without ffmpeg it stops before rendering and names the package to install.
    Render(super::render_cmd::RenderArgs),
    /// A live viewer (a window; needs an X display, e.g. Xvfb): kinesthetic teaching with the
    /// mouse (the arms in teaching mode; double-click a hand, Ctrl + right drag pulls it with
    /// MuJoCo's perturbation spring, B moves both hands together), recording at 30 Hz (R) and
    /// saving to our CSV or the authors' .npz (S, --save); executing the learned policies (E),
    /// where dragging an arm is an interactive correction that becomes the new demonstration
    /// when the run ends; keyboard teleoperation of the selected arm's attractor (Y). The
    /// simulation runs at 1 kHz paced to real time; the real-time factor is shown and printed.
    /// F1 lists the keys. What it does is printed on stderr as `studio: ...` lines.
    Studio(super::studio::StudioArgs),
    /// Export runs for other tools. `simple export lerobot RUN_DIR... --out DATASET_DIR`
    /// writes a LeRobotDataset v3.0 (lerobot 0.4.0–0.6.1: ACT, Diffusion Policy, pi0) from
    /// run folders or study folders: one episode per run, its execution phase resampled at
    /// --fps (never above the run's log rate), videos rendered headless at one frame per row.
    #[command(subcommand)]
    Export(super::export_cmd::ExportCommand),
}

/// The subcommands of `simple model`.
#[derive(Subcommand, Debug)]
pub enum ModelCommand {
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
        #[arg(long, value_parser = validate::side)]
        arm: Side,
        /// Seven joint angles in rad, comma-separated, within the joint limits,
        /// e.g. 0,-0.785,0,-2.356,0,1.571,0.785.
        #[arg(long, allow_hyphen_values = true, value_parser = validate::joint_angles)]
        q: [f64; 7],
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

/// Validates a parsed command line and runs it.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Model(ModelCommand::Check { file }) => super::model_cmd::check(&file),
        Command::Model(ModelCommand::Fk { scene, arm, q }) => super::model_cmd::fk(&scene, arm, &q),
        Command::Model(ModelCommand::Info { scene }) => super::model_cmd::info(&scene),
        Command::Model(ModelCommand::Generate { out }) => super::model_cmd::generate(&out),
        Command::Reproduce {
            quick,
            log_rate,
            out,
            jobs,
            seed,
            resume,
            shard,
        } => super::reproduce_cmd::reproduce(ReproduceInputs {
            out,
            plan: Plan {
                quick,
                seed,
                log_rate_hz: log_rate,
            },
            jobs: jobs as usize,
            resume,
            shard,
        }),
        Command::Run {
            study,
            quick,
            out,
            jobs,
            config,
        } => super::run_cmd::run(RunInputs {
            study: super::run_cmd::find_study(&study)?,
            plan: Plan {
                quick,
                seed: 0,
                log_rate_hz: if quick { 10.0 } else { 50.0 },
            },
            layers: config.layers(&[])?,
            out: out.unwrap_or_else(|| PathBuf::from("results").join(&study)),
            jobs: jobs as usize,
            print_config: config.print_config,
        }),
        Command::Sweep {
            spec,
            out,
            jobs,
            resume,
            shard,
        } => super::sweep_cmd::run(super::sweep_cmd::SweepInputs::new(
            &spec,
            out,
            jobs as usize,
            resume,
            shard,
        )?),
        Command::Merge { dirs, out } => super::reproduce_cmd::merge(&dirs, &out),
        Command::CheckSafety { dirs } => super::run_cmd::check_safety(&dirs),
        Command::Studio(args) => super::studio::studio(args),
        Command::Export(super::export_cmd::ExportCommand::Lerobot(args)) => {
            super::export_cmd::lerobot(args)
        }
        Command::Render(args) => {
            super::render_cmd::render(super::render_cmd::RenderInputs::new(args)?)
        }
        Command::Teach {
            scene,
            arm,
            path,
            seed,
            rate,
            out,
            run,
            log_rate,
        } => {
            let session = SessionArgs {
                scene,
                rate,
                coupled: false,
            };
            let run = RunFolderArgs {
                dir: run,
                log_rate_hz: log_rate,
            };
            super::session_cmd::teach(TeachInputs::new(&session, arm, &path, seed, &out, &run)?)
        }
        Command::Execute {
            scene,
            demos,
            rate,
            coupled,
            log_rate,
            out,
        } => {
            let session = SessionArgs {
                scene,
                rate,
                coupled,
            };
            super::session_cmd::execute(ExecuteInputs::new(&session, &demos, log_rate, &out)?)
        }
        Command::Correct {
            scene,
            demos,
            pushes,
            holds,
            seed,
            rate,
            coupled,
            out,
            run,
            log_rate,
        } => {
            let session = SessionArgs {
                scene,
                rate,
                coupled,
            };
            let flags = CorrectFlags {
                demos: &demos,
                pushes: &pushes,
                holds: &holds,
                seed,
            };
            let run = RunFolderArgs {
                dir: run,
                log_rate_hz: log_rate,
            };
            super::session_cmd::correct(CorrectInputs::new(&session, flags, &out, &run)?)
        }
    }
}

/// The `simple` binary's `main`.
pub fn main() -> ExitCode {
    super::exit(run(Cli::parse()))
}
