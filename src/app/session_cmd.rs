//! `simple teach`, `simple execute` and `simple correct`: Algorithm 1 from the command line.
//! Each takes its flags as plain values (`*Args`), validates them into typed inputs (files
//! loaded, rates checked), then runs.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use super::session_args::{load_demos, read_waypoints};
pub use super::session_args::{
    load_model, ActionArg, DemoArg, SessionArgs, SessionInputs, WaypointRow,
};
use super::{ArgError, CliError};
use crate::execution::log::trajectory_csv;
use crate::execution::{Session, SessionParams, SessionResult};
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
    super::check_writable(&out)?;
    let io = CliError::bad_input;
    crate::io::write_atomic(&out.join("trajectory.csv"), &trajectory_csv(&result.log))
        .map_err(io)?;
    // The full joint positions at the log's instants: what `simple render OUT` replays.
    crate::io::write_atomic(
        &out.join("qpos.csv"),
        &crate::execution::replay::qpos_csv(&session.model, &result.frames),
    )
    .map_err(io)?;
    write_recording(&result.recording, &out.join("executed.csv"))?;
    let safety = crate::experiment::safety::session_rows(None, "execute", &result);
    crate::experiment::safety::write(&out, &safety).map_err(io)?;
    let manifest = serde_json::json!({
        "scene": session.scene.display().to_string(),
        "demos": demo_files.iter().map(|d| serde_json::json!({"arm": d.side.name(), "file": d.path.display().to_string()})).collect::<Vec<_>>(),
        "finished": result.finished,
        "parameters": session.params,
    });
    crate::io::write_manifest(&out, "execute", &manifest).map_err(io)?;
    Ok(format!(
        "executed {:.2} s; finished per arm (left, right): {:?}; wrote {}\n",
        result.duration,
        result.finished,
        out.join("trajectory.csv").display()
    ))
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
}

impl TeachInputs {
    /// Validates `simple teach`'s flags.
    pub fn new(
        session: &SessionArgs,
        side: Side,
        waypoints: &Path,
        seed: u64,
        out: &Path,
    ) -> Result<TeachInputs, CliError> {
        Ok(TeachInputs {
            session: session.validate()?,
            side,
            waypoints: read_waypoints(waypoints)?,
            seed,
            out: out.to_owned(),
        })
    }
}

/// `simple teach`: the teacher drags `side` along the waypoints in teaching mode; the
/// recording of that drag is the demonstration.
pub fn teach(inputs: TeachInputs) -> Result<String, CliError> {
    let TeachInputs {
        session: SessionInputs { model, params, .. },
        side,
        waypoints,
        seed,
        out,
    } = inputs;
    let arm = side.index();
    // The base frame of the arm, and where its end-effector starts.
    let probe = Session::new(
        &model,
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
    let result = run_session(&model, vec![None, None], teacher, params)?;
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
    Ok(format!(
        "taught {samples} samples over {:.2} s; wrote {}\n",
        end - begin,
        out.display()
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
}

impl CorrectInputs {
    /// Validates `simple correct`'s flags into the teacher's script.
    pub fn new(
        session: &SessionArgs,
        demos: &[DemoArg],
        pushes: &[ActionArg],
        holds: &[ActionArg],
        seed: u64,
        out: &Path,
    ) -> Result<CorrectInputs, CliError> {
        let session = session.validate()?;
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
        Ok(CorrectInputs {
            session,
            demos: arm_demos,
            sides: demos.iter().map(|d| d.side).collect(),
            teacher,
            out: out.to_owned(),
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
    } = inputs;
    let result = run_session(&session.model, demos, teacher, session.params)?;
    let rec = Recording {
        arms: result
            .recording
            .arms
            .into_iter()
            .filter(|(s, _)| sides.contains(s))
            .collect(),
    };
    write_recording(&rec, &out)?;
    Ok(format!(
        "corrected over {:.2} s; wrote {}\n",
        result.duration,
        out.display()
    ))
}
