//! `simple teach`, `simple execute` and `simple correct`: Algorithm 1 from the command line.
//! Each takes its flags as plain values (`*Args`), validates them into typed inputs (files
//! loaded, rates checked), then runs.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use super::{validate, ArgError, CliError};
use crate::execution::log::trajectory_csv;
use crate::execution::{Session, SessionParams, SessionResult};
use crate::mujoco::Model;
use crate::policy::{ArmDemo, DemoError, Recording};
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::{Action, ActionKind, HandParams, Teacher, Waypoint};

/// A `--demo side=FILE` argument.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoArg {
    /// The arm.
    pub side: Side,
    /// The file (our CSV or an authors' .npz).
    pub path: PathBuf,
}

impl std::str::FromStr for DemoArg {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<DemoArg, ArgError> {
        let (side, path) = s
            .split_once('=')
            .ok_or_else(|| ArgError::DemoSpec(s.to_owned()))?;
        Ok(DemoArg {
            side: validate::side(side)?,
            path: PathBuf::from(path),
        })
    }
}

/// A `--push arm:start:end:dx,dy,dz` or `--hold arm:start:end` argument (times in s of the
/// execution, offsets in m in the world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionArg {
    /// The arm.
    pub side: Side,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// The push's offset, m.
    pub offset: Option<Vector3<f64>>,
    text: String,
}

impl std::str::FromStr for ActionArg {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<ActionArg, ArgError> {
        let bad = || ArgError::ActionSpec(s.to_owned());
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() < 3 || parts.len() > 4 {
            return Err(bad());
        }
        let num = |t: &str| validate::finite(t).map_err(|_| bad());
        let (start_s, end_s) = (num(parts[1])?, num(parts[2])?);
        if !(start_s >= 0.0 && end_s > start_s) {
            return Err(bad());
        }
        let offset = match parts.get(3) {
            None => None,
            Some(o) => {
                let v: Vec<f64> = o.split(',').map(num).collect::<Result<_, _>>()?;
                let v: [f64; 3] = v.as_slice().try_into().map_err(|_| bad())?;
                Some(Vector3::from(v))
            }
        };
        Ok(ActionArg {
            side: validate::side(parts[0])?,
            start_s,
            end_s,
            offset,
            text: s.to_owned(),
        })
    }
}

/// Loads a model, turning every load problem into bad input (exit code 2).
pub fn load_model(scene: &Path) -> Result<Model, CliError> {
    Ok(Model::from_xml_file(scene)?)
}

/// Reads every `--demo` into one demonstration per arm of the scene (None: not given).
fn load_demos(demos: &[DemoArg], rate: f64) -> Result<Vec<Option<ArmDemo>>, CliError> {
    if demos.is_empty() {
        return Err(ArgError::NoDemo.into());
    }
    let mut out = vec![None, None];
    for d in demos {
        let rec = Recording::read(&d.path, rate, d.side)?;
        let demo = rec.arm(d.side).cloned().ok_or_else(|| ArgError::DemoArm {
            path: d.path.clone(),
            side: d.side,
        })?;
        let slot = &mut out[d.side.index()];
        if slot.is_some() {
            return Err(ArgError::DemoTwice { side: d.side }.into());
        }
        *slot = Some(demo);
    }
    Ok(out)
}

/// The flags every session command shares, as parsed.
#[derive(Debug, Clone)]
pub struct SessionArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Sample rate of .npz files and policy rate, Hz.
    pub rate: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupled: bool,
}

/// A scene and session parameters, validated.
pub struct SessionInputs {
    /// The scene file, for the manifest.
    pub scene: PathBuf,
    /// The compiled scene.
    pub model: Model,
    /// The session's parameters.
    pub params: SessionParams,
}

impl SessionArgs {
    /// Loads the scene (the rate was checked by its parser, [`validate::rate_hz`]).
    pub fn validate(&self) -> Result<SessionInputs, CliError> {
        Ok(SessionInputs {
            scene: self.scene.clone(),
            model: load_model(&self.scene)?,
            params: SessionParams {
                rate_hz: self.rate,
                coupling: self.coupled.then(crate::control::CouplingParams::default),
                ..SessionParams::default()
            },
        })
    }
}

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
/// DIR/trajectory.csv, DIR/executed.csv and DIR/manifest.json.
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
    write_recording(&result.recording, &out.join("executed.csv"))?;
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

/// A waypoint as read: position (m, base frame) and optional orientation (w, x, y, z).
type WaypointRow = ([f64; 3], Option<[f64; 4]>);

/// Reads waypoints (x_m, y_m, z_m in the arm's base frame, optionally qw, qx, qy, qz).
fn read_waypoints(path: &Path) -> Result<Vec<WaypointRow>, DemoError> {
    let format = |line: Option<usize>, message: String| DemoError::Format {
        path: path.display().to_string(),
        message: match line {
            Some(l) => format!("line {l}: {message}"),
            None => message,
        },
    };
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format(None, e.to_string()))?;
    let h = r
        .headers()
        .map_err(|e| format(Some(1), e.to_string()))?
        .clone();
    let col = |names: &[&str]| h.iter().position(|c| names.contains(&c));
    let (Some(x), Some(y), Some(z)) = (col(&["x_m", "x"]), col(&["y_m", "y"]), col(&["z_m", "z"]))
    else {
        return Err(format(None, "needs columns x_m, y_m, z_m".into()));
    };
    let q = [col(&["qw"]), col(&["qx"]), col(&["qy"]), col(&["qz"])];
    let mut out = Vec::new();
    for (row, rec) in r.records().enumerate() {
        let line = row + 2;
        let rec = rec.map_err(|e| format(Some(line), e.to_string()))?;
        let num = |c: usize| -> Result<f64, DemoError> {
            rec.get(c)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| format(Some(line), "not a finite number".into()))
        };
        let p = [num(x)?, num(y)?, num(z)?];
        let rot = match q {
            [Some(a), Some(b), Some(c), Some(d)] => Some([num(a)?, num(b)?, num(c)?, num(d)?]),
            _ => None,
        };
        out.push((p, rot));
    }
    if out.is_empty() {
        return Err(format(None, "no waypoints".into()));
    }
    Ok(out)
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
                kind: ActionKind::Push {
                    offset,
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
