//! `simple teach`, `simple execute` and `simple correct`: Algorithm 1 from the command line.
//! Each takes its flags as plain values (`*Args`), validates them into typed inputs (files
//! loaded, rates checked), then runs. Each can write its session as a run folder
//! (`write_run_folder`: what `simple render` replays and `simple export lerobot` exports);
//! `simple execute` always does, `simple teach` and `simple correct` with `--run DIR`.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use super::session_args::{load_demos, read_waypoints};
pub use super::session_args::{
    load_model, ActionArg, DemoArg, SessionArgs, SessionInputs, WaypointRow,
};
use super::{ArgError, CliError};
use crate::execution::log::trajectory_csv;
use crate::execution::{Session, SessionParams, SessionResult};
use crate::experiment::bimanual::RunKind;
use crate::mujoco::Model;
use crate::policy::{ArmDemo, Recording};
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::{Action, ActionKind, HandParams, Teacher, Waypoint};

fn run_session(
    model: &Model,
    demos: Vec<Option<ArmDemo>>,
    teacher: Teacher,
    params: SessionParams,
) -> Result<SessionResult, CliError> {
    let mut session = Session::new(model, &Side::BOTH, demos, teacher, params)?;
    Ok(session.run()?)
}

/// Writes a recording as our CSV, or the authors' .npz if the path ends in .npz.
fn write_recording(rec: &Recording, path: &Path) -> Result<(), CliError> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
    {
        Ok(rec.write_npz(path)?)
    } else {
        rec.write_csv(path).map_err(CliError::bad_input)
    }
}

/// Writes the session `result` as the run folder `dir`: trajectory.csv (the log, approach
/// included), qpos.csv (the scene's joint positions at the same instants), safety.csv (its
/// safety peaks, for `simple check-safety`) and manifest.json (written by `command`, with the
/// scene, the run's `kind`, the session parameters and `config`'s entries).
fn write_run_folder(
    dir: &Path,
    command: &str,
    kind: RunKind,
    session: &SessionInputs,
    result: &SessionResult,
    config: serde_json::Value,
) -> Result<(), CliError> {
    super::check_writable(dir)?;
    let io = CliError::bad_input;
    crate::io::write_atomic(&dir.join("trajectory.csv"), &trajectory_csv(&result.log))
        .map_err(io)?;
    crate::io::write_atomic(
        &dir.join("qpos.csv"),
        &crate::execution::replay::qpos_csv(&session.model, &result.frames),
    )
    .map_err(io)?;
    let safety = crate::experiment::safety::session_rows(None, command, result);
    crate::experiment::safety::write(dir, &safety).map_err(io)?;
    let mut manifest = serde_json::json!({
        "scene": session.scene.display().to_string(),
        "kind": kind.name(),
    });
    if let (Some(m), serde_json::Value::Object(extra)) = (manifest.as_object_mut(), config) {
        m.extend(extra);
    }
    manifest["parameters"] = serde_json::to_value(&session.params).unwrap_or_default();
    crate::io::write_manifest(dir, command, &manifest).map_err(io)?;
    Ok(())
}

/// `simple execute`, validated: the scene, the demonstrations, the parameters, the folder.
pub struct ExecuteInputs {
    /// Scene and parameters.
    pub session: SessionInputs,
    /// The demonstration files given, for the manifest.
    pub demo_files: Vec<DemoArg>,
    /// Per arm, its demonstration.
    pub demos: Vec<Option<ArmDemo>>,
    /// The output folder.
    pub out: PathBuf,
}

impl ExecuteInputs {
    /// Validates `simple execute`'s flags.
    pub fn new(
        session: &SessionArgs,
        demos: &[DemoArg],
        log_rate: f64,
        out: &Path,
    ) -> Result<ExecuteInputs, CliError> {
        let mut s = session.validate()?;
        s.params.log_rate_hz = log_rate;
        let arm_demos = load_demos(demos, s.params.rate_hz)?;
        Ok(ExecuteInputs {
            session: s,
            demo_files: demos.to_vec(),
            demos: arm_demos,
            out: out.to_owned(),
        })
    }
}

/// `simple execute`: runs the demonstrations from their start poses and writes
/// DIR/trajectory.csv, DIR/qpos.csv (for `simple render`), DIR/executed.csv, DIR/safety.csv
/// (the run's safety peaks, for `simple check-safety`) and DIR/manifest.json.
pub fn execute(inputs: ExecuteInputs) -> Result<String, CliError> {
    let ExecuteInputs {
        session,
        demo_files,
        demos,
        out,
    } = inputs;
    let result = run_session(
        &session.model,
        demos,
        Teacher::idle(),
        session.params.clone(),
    )?;
    let config = serde_json::json!({
        "demos": demo_files.iter().map(|d| serde_json::json!({"arm": d.side.name(), "file": d.path.display().to_string()})).collect::<Vec<_>>(),
        "finished": result.finished,
    });
    write_run_folder(
        &out,
        "execute",
        RunKind::Execution,
        &session,
        &result,
        config,
    )?;
    write_recording(&result.recording, &out.join("executed.csv"))?;
    Ok(format!(
        "executed {:.2} s; finished per arm (left, right): {:?}; wrote {}\n",
        result.duration,
        result.finished,
        out.join("trajectory.csv").display()
    ))
}

/// `--run DIR` and `--log-rate` of `simple teach` and `simple correct`: the session also
/// written as a run folder, logged at this rate.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFolderArgs {
    /// The run folder to write, if any.
    pub dir: Option<PathBuf>,
    /// Rate of its trajectory.csv, Hz.
    pub log_rate_hz: f64,
}

impl RunFolderArgs {
    /// Sets the session's log rate and checks that the folder can be written (exit 2 before
    /// the session runs).
    fn apply(&self, session: &mut SessionInputs) -> Result<Option<PathBuf>, CliError> {
        session.params.log_rate_hz = self.log_rate_hz;
        if let Some(d) = &self.dir {
            super::check_writable(d)?;
        }
        Ok(self.dir.clone())
    }
}

/// `simple teach`, validated.
pub struct TeachInputs {
    /// Scene and parameters.
    pub session: SessionInputs,
    /// The arm taught.
    pub side: Side,
    /// Where the hand drags it (base frame).
    pub waypoints: Vec<WaypointRow>,
    /// The teacher's seed.
    pub seed: u64,
    /// The demonstration file to write.
    pub out: PathBuf,
    /// The waypoints file, for the run folder's manifest.
    pub path: PathBuf,
    /// The run folder to write, if any.
    pub run: Option<PathBuf>,
}

impl TeachInputs {
    /// Validates `simple teach`'s flags.
    pub fn new(
        session: &SessionArgs,
        side: Side,
        waypoints: &Path,
        seed: u64,
        out: &Path,
        run: &RunFolderArgs,
    ) -> Result<TeachInputs, CliError> {
        let mut s = session.validate()?;
        let waypoint_rows = read_waypoints(waypoints)?;
        Ok(TeachInputs {
            run: run.apply(&mut s)?,
            session: s,
            side,
            waypoints: waypoint_rows,
            seed,
            out: out.to_owned(),
            path: waypoints.to_owned(),
        })
    }
}

/// `simple teach`: the teacher drags `side` along the waypoints in teaching mode; the
/// recording of that drag is the demonstration.
pub fn teach(inputs: TeachInputs) -> Result<String, CliError> {
    let TeachInputs {
        session,
        side,
        waypoints,
        seed,
        out,
        path,
        run,
    } = inputs;
    let (model, params) = (&session.model, session.params.clone());
    let arm = side.index();
    // The base frame of the arm, and where its end-effector starts.
    let probe = Session::new(
        model,
        &Side::BOTH,
        vec![None, None],
        Teacher::idle(),
        params.clone(),
    )?;
    let base = Vector3::from(probe.plant().data.body_pos(probe.plant().arms()[arm].base));
    let start = probe.plant().states()[arm].pos;
    drop(probe);
    let wps: Vec<Waypoint> = waypoints
        .iter()
        .map(|(p, q)| Waypoint {
            pos: base + Vector3::from(*p),
            rot: q.map(|q| {
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
            }),
        })
        .collect();
    let mut teacher = Teacher::new(
        HandParams::default(),
        Vec::new(),
        &mut Rng::for_unit(seed, "teach", arm as u64),
    );
    let begin = 0.5;
    let end = begin + teacher.demonstration_time(start, &wps) + 0.5;
    teacher.push(Action {
        arm,
        start_s: begin,
        end_s: end,
        kind: ActionKind::Demonstrate { waypoints: wps },
    });
    let result = run_session(model, vec![None, None], teacher, params)?;
    let full = result
        .recording
        .arm(side)
        .cloned()
        .expect("every arm is recorded");
    // Keep the samples of the drag itself, with time from 0.
    let demo = full.window(begin, end);
    let samples = demo.len();
    let rec = Recording {
        arms: vec![(side, demo)],
    };
    write_recording(&rec, &out)?;
    if let Some(dir) = &run {
        let config = serde_json::json!({
            "arm": side.name(),
            "waypoints": path.display().to_string(),
            "seed": seed,
            "demonstration": out.display().to_string(),
            "demonstration_window_s": [begin, end],
        });
        write_run_folder(
            dir,
            "teach",
            RunKind::Demonstration,
            &session,
            &result,
            config,
        )?;
    }
    Ok(format!(
        "taught {samples} samples over {:.2} s; wrote {}{}\n",
        end - begin,
        out.display(),
        run.map_or(String::new(), |d| format!(
            " and the run folder {}",
            d.display()
        ))
    ))
}

/// `simple correct`, validated.
pub struct CorrectInputs {
    /// Scene and parameters.
    pub session: SessionInputs,
    /// Per arm, its demonstration.
    pub demos: Vec<Option<ArmDemo>>,
    /// The arms given, whose recordings are written.
    pub sides: Vec<Side>,
    /// The teacher's actions.
    pub teacher: Teacher,
    /// The new demonstration file.
    pub out: PathBuf,
    /// The run folder to write, if any.
    pub run: Option<PathBuf>,
    /// What the manifest records of the flags: demonstrations, pushes, holds, seed.
    pub flags: serde_json::Value,
}

/// The teacher's actions and seed as given, for a manifest.
pub struct CorrectFlags<'a> {
    /// ARM=FILE per arm.
    pub demos: &'a [DemoArg],
    /// The pushes.
    pub pushes: &'a [ActionArg],
    /// The holds.
    pub holds: &'a [ActionArg],
    /// The teacher's seed.
    pub seed: u64,
}

impl CorrectInputs {
    /// Validates `simple correct`'s flags into the teacher's script.
    pub fn new(
        session: &SessionArgs,
        flags: CorrectFlags<'_>,
        out: &Path,
        run: &RunFolderArgs,
    ) -> Result<CorrectInputs, CliError> {
        let CorrectFlags {
            demos,
            pushes,
            holds,
            seed,
        } = flags;
        let mut session = session.validate()?;
        let run = run.apply(&mut session)?;
        let arm_demos = load_demos(demos, session.params.rate_hz)?;
        let mut teacher = Teacher::new(
            HandParams::default(),
            Vec::new(),
            &mut Rng::for_unit(seed, "correct", 0),
        );
        for p in pushes {
            let offset = p
                .offset
                .ok_or_else(|| ArgError::PushOffset(p.text.clone()))?;
            teacher.push(Action {
                arm: p.side.index(),
                start_s: p.start_s,
                end_s: p.end_s,
                kind: ActionKind::Press {
                    force: offset,
                    ramp_s: 0.5_f64.min(0.5 * (p.end_s - p.start_s)),
                },
            });
        }
        for h in holds {
            teacher.push(Action {
                arm: h.side.index(),
                start_s: h.start_s,
                end_s: h.end_s,
                kind: ActionKind::Hold,
            });
        }
        let texts = |a: &[ActionArg]| a.iter().map(|x| x.text.clone()).collect::<Vec<_>>();
        let flags = serde_json::json!({
            "demos": demos.iter().map(|d| serde_json::json!({"arm": d.side.name(), "file": d.path.display().to_string()})).collect::<Vec<_>>(),
            "pushes": texts(pushes),
            "holds": texts(holds),
            "seed": seed,
            "correction": out.display().to_string(),
        });
        Ok(CorrectInputs {
            session,
            demos: arm_demos,
            sides: demos.iter().map(|d| d.side).collect(),
            teacher,
            out: out.to_owned(),
            run,
            flags,
        })
    }
}

/// `simple correct`: executes while the teacher pushes or holds, and writes what the arms did
/// as the new demonstration.
pub fn correct(inputs: CorrectInputs) -> Result<String, CliError> {
    let CorrectInputs {
        session,
        demos,
        sides,
        teacher,
        out,
        run,
        flags,
    } = inputs;
    let result = run_session(&session.model, demos, teacher, session.params.clone())?;
    let rec = Recording {
        arms: result
            .recording
            .arms
            .iter()
            .filter(|(s, _)| sides.contains(s))
            .cloned()
            .collect(),
    };
    write_recording(&rec, &out)?;
    if let Some(dir) = &run {
        write_run_folder(
            dir,
            "correct",
            RunKind::Correction,
            &session,
            &result,
            flags,
        )?;
    }
    Ok(format!(
        "corrected over {:.2} s; wrote {}{}\n",
        result.duration,
        out.display(),
        run.map_or(String::new(), |d| format!(
            " and the run folder {}",
            d.display()
        ))
    ))
}
