//! `simple teach`, `simple execute` and `simple correct`: Algorithm 1 from the command line.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};

use super::CliError;
use crate::execution::{Session, SessionParams, SessionResult};
use crate::experiment::output::write_manifest;
use crate::experiment::seed::Rng;
use crate::mujoco::Model;
use crate::policy::{ArmDemo, Recording};
use crate::scene::Side;
use crate::teacher::{Action, ActionKind, HandParams, Teacher, Waypoint};

/// A `--demo side=FILE` argument.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoArg {
    pub side: Side,
    pub path: PathBuf,
}

impl std::str::FromStr for DemoArg {
    type Err = String;
    fn from_str(s: &str) -> Result<DemoArg, String> {
        let (side, path) = s
            .split_once('=')
            .ok_or_else(|| format!("{s:?}: expected ARM=FILE, e.g. right=demo.csv"))?;
        Ok(DemoArg {
            side: side.parse()?,
            path: PathBuf::from(path),
        })
    }
}

/// A `--push arm:start:end:dx,dy,dz` or `--hold arm:start:end` argument (times in s of the
/// execution, offsets in m in the world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionArg {
    pub side: Side,
    pub start_s: f64,
    pub end_s: f64,
    pub offset: Option<Vector3<f64>>,
}

impl std::str::FromStr for ActionArg {
    type Err = String;
    fn from_str(s: &str) -> Result<ActionArg, String> {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() < 3 || parts.len() > 4 {
            return Err(format!("{s:?}: expected ARM:START:END[:DX,DY,DZ]"));
        }
        let num = |t: &str| -> Result<f64, String> {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{t:?} is not a finite number"))
        };
        let (start_s, end_s) = (num(parts[1])?, num(parts[2])?);
        if !(start_s >= 0.0 && end_s > start_s) {
            return Err(format!("{s:?}: need 0 ≤ START < END"));
        }
        let offset = match parts.get(3) {
            None => None,
            Some(o) => {
                let v: Vec<f64> = o.split(',').map(num).collect::<Result<_, _>>()?;
                if v.len() != 3 {
                    return Err(format!("{o:?}: expected DX,DY,DZ"));
                }
                Some(Vector3::new(v[0], v[1], v[2]))
            }
        };
        Ok(ActionArg {
            side: parts[0].parse()?,
            start_s,
            end_s,
            offset,
        })
    }
}

fn load_model(scene: &Path) -> Result<Model, CliError> {
    super::model_cmd::load(scene)
}

fn bad(e: impl std::fmt::Display) -> CliError {
    CliError::bad_input(e.to_string())
}

/// Reads every `--demo` into one demonstration per arm of the scene (None: not given).
fn load_demos(demos: &[DemoArg], rate: f64) -> Result<Vec<Option<ArmDemo>>, CliError> {
    if demos.is_empty() {
        return Err(CliError::bad_input("give at least one --demo ARM=FILE"));
    }
    let mut out = vec![None, None];
    for d in demos {
        let rec = Recording::read(&d.path, rate, d.side).map_err(bad)?;
        let demo = rec.arm(d.side).cloned().ok_or_else(|| {
            CliError::bad_input(format!(
                "{}: no {} arm in it",
                d.path.display(),
                d.side.name()
            ))
        })?;
        let slot = &mut out[Side::BOTH
            .iter()
            .position(|s| *s == d.side)
            .expect("two sides")];
        if slot.is_some() {
            return Err(CliError::bad_input(format!(
                "--demo {} given twice",
                d.side.name()
            )));
        }
        *slot = Some(demo);
    }
    Ok(out)
}

fn session_params(rate: f64, coupled: bool) -> Result<SessionParams, CliError> {
    if !(rate.is_finite() && rate > 0.0 && rate <= 1000.0) {
        return Err(CliError::bad_input(format!(
            "--rate {rate}: expected 0 < rate ≤ 1000 Hz"
        )));
    }
    Ok(SessionParams {
        rate_hz: rate,
        coupling: coupled.then(crate::control::CouplingParams::default),
        ..SessionParams::default()
    })
}

fn run_session(
    model: &Model,
    demos: Vec<Option<ArmDemo>>,
    teacher: Teacher,
    params: SessionParams,
) -> Result<SessionResult, CliError> {
    let mut session =
        Session::new(model, &Side::BOTH, demos, teacher, params).map_err(CliError::from)?;
    session
        .run()
        .map_err(|e| CliError::failure(format!("the simulation failed: {e}")))
}

/// Writes a recording as our CSV, or the authors' .npz if the path ends in .npz.
fn write_recording(rec: &Recording, path: &Path) -> Result<(), CliError> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
    {
        rec.write_npz(path).map_err(bad)
    } else {
        rec.write_csv(path)
            .map_err(|e| CliError::bad_input(format!("cannot write {}: {e}", path.display())))
    }
}

/// `simple execute`: runs the demonstrations from their start poses and writes
/// DIR/trajectory.csv, DIR/executed.csv and DIR/manifest.json.
pub fn execute(
    scene: &Path,
    demos: &[DemoArg],
    rate: f64,
    coupled: bool,
    log_rate: f64,
    out: &Path,
) -> Result<String, CliError> {
    let model = load_model(scene)?;
    if !(log_rate.is_finite() && log_rate > 0.0 && log_rate <= 1000.0) {
        return Err(CliError::bad_input(format!(
            "--log-rate {log_rate}: expected 0 < rate ≤ 1000 Hz"
        )));
    }
    let params = SessionParams {
        log_rate_hz: log_rate,
        ..session_params(rate, coupled)?
    };
    let arm_demos = load_demos(demos, rate)?;
    let result = run_session(&model, arm_demos, Teacher::idle(), params.clone())?;
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::bad_input(format!("cannot create {}: {e}", out.display())))?;
    let io = |e: std::io::Error| {
        CliError::bad_input(format!("cannot write into {}: {e}", out.display()))
    };
    result.log.write(&out.join("trajectory.csv")).map_err(io)?;
    write_recording(&result.recording, &out.join("executed.csv"))?;
    let manifest = serde_json::json!({
        "scene": scene.display().to_string(),
        "demos": demos.iter().map(|d| serde_json::json!({"arm": d.side.name(), "file": d.path.display().to_string()})).collect::<Vec<_>>(),
        "finished": result.finished,
        "parameters": params,
    });
    write_manifest(out, "execute", &manifest).map_err(io)?;
    Ok(format!(
        "executed {:.2} s; finished per arm (left, right): {:?}; wrote {}\n",
        result.duration,
        result.finished,
        out.join("trajectory.csv").display()
    ))
}

/// Reads waypoints (x_m, y_m, z_m in the arm's base frame, optionally qw, qx, qy, qz).
/// A waypoint as read: position (m, base frame) and optional orientation (w, x, y, z).
type WaypointRow = ([f64; 3], Option<[f64; 4]>);

fn read_waypoints(path: &Path) -> Result<Vec<WaypointRow>, CliError> {
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| CliError::bad_input(format!("{}: {e}", path.display())))?;
    let h = r.headers().map_err(bad)?.clone();
    let col = |names: &[&str]| h.iter().position(|c| names.contains(&c));
    let xyz = [col(&["x_m", "x"]), col(&["y_m", "y"]), col(&["z_m", "z"])];
    if xyz.iter().any(Option::is_none) {
        return Err(CliError::bad_input(format!(
            "{}: needs columns x_m, y_m, z_m",
            path.display()
        )));
    }
    let q = [col(&["qw"]), col(&["qx"]), col(&["qy"]), col(&["qz"])];
    let mut out = Vec::new();
    for (row, rec) in r.records().enumerate() {
        let rec = rec.map_err(bad)?;
        let num = |c: usize| -> Result<f64, CliError> {
            rec.get(c)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    CliError::bad_input(format!(
                        "{}: line {}: not a finite number",
                        path.display(),
                        row + 2
                    ))
                })
        };
        let p = [
            num(xyz[0].unwrap_or(0))?,
            num(xyz[1].unwrap_or(0))?,
            num(xyz[2].unwrap_or(0))?,
        ];
        let rot = if q.iter().all(Option::is_some) {
            Some([
                num(q[0].unwrap_or(0))?,
                num(q[1].unwrap_or(0))?,
                num(q[2].unwrap_or(0))?,
                num(q[3].unwrap_or(0))?,
            ])
        } else {
            None
        };
        out.push((p, rot));
    }
    if out.is_empty() {
        return Err(CliError::bad_input(format!(
            "{}: no waypoints",
            path.display()
        )));
    }
    Ok(out)
}

/// `simple teach`: the teacher drags `side` along the waypoints in teaching mode; the
/// recording of that drag is the demonstration.
pub fn teach(
    scene: &Path,
    side: Side,
    waypoints: &Path,
    seed: u64,
    rate: f64,
    out: &Path,
) -> Result<String, CliError> {
    let model = load_model(scene)?;
    let params = session_params(rate, false)?;
    let points = read_waypoints(waypoints)?;
    let arm = Side::BOTH
        .iter()
        .position(|s| *s == side)
        .expect("two sides");
    // The base frame of the arm, and where its end-effector starts.
    let probe = Session::new(
        &model,
        &Side::BOTH,
        vec![None, None],
        Teacher::idle(),
        params.clone(),
    )
    .map_err(|e| CliError::bad_input(e.to_string()))?;
    let base = probe.robot.data.body_pos(probe.robot.arms()[arm].base);
    let start = probe.robot.states()[arm].pos;
    drop(probe);
    let base = Vector3::from(base);
    let wps: Vec<Waypoint> = points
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
    let keep: Vec<usize> = (0..full.len())
        .filter(|&i| full.times[i] >= begin && full.times[i] <= end)
        .collect();
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let mut demo = ArmDemo::new(
        keep.iter()
            .map(|&i| full.times[i] - full.times[keep[0]])
            .collect(),
        keep.iter().map(|&i| full.positions[i]).collect(),
    );
    demo.orientations = full
        .orientations
        .as_ref()
        .map(|o| keep.iter().map(|&i| o[i]).collect());
    demo.gripper = full.gripper.as_ref().map(|g| pick(g));
    let rec = Recording {
        arms: vec![(side, demo)],
    };
    write_recording(&rec, out)?;
    Ok(format!(
        "taught {} samples over {:.2} s; wrote {}\n",
        keep.len(),
        end - begin,
        out.display()
    ))
}

// The subcommand's flags, one by one, as the CLI parsed them.
#[allow(clippy::too_many_arguments)]
/// `simple correct`: executes while the teacher pushes or holds, and writes what the arms did
/// as the new demonstration.
pub fn correct(
    scene: &Path,
    demos: &[DemoArg],
    pushes: &[ActionArg],
    holds: &[ActionArg],
    seed: u64,
    rate: f64,
    coupled: bool,
    out: &Path,
) -> Result<String, CliError> {
    let model = load_model(scene)?;
    let params = session_params(rate, coupled)?;
    let arm_demos = load_demos(demos, rate)?;
    let mut teacher = Teacher::new(
        HandParams::default(),
        Vec::new(),
        &mut Rng::for_unit(seed, "correct", 0),
    );
    for p in pushes {
        let offset = p
            .offset
            .ok_or_else(|| CliError::bad_input("--push needs an offset DX,DY,DZ"))?;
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
    let given: Vec<Side> = demos.iter().map(|d| d.side).collect();
    let result = run_session(&model, arm_demos, teacher, params)?;
    let rec = Recording {
        arms: result
            .recording
            .arms
            .into_iter()
            .filter(|(s, _)| given.contains(s))
            .collect(),
    };
    write_recording(&rec, out)?;
    Ok(format!(
        "corrected over {:.2} s; wrote {}\n",
        result.duration,
        out.display()
    ))
}
