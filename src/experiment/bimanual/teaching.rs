//! Kinesthetic teaching as the simulated teacher plans it: a demonstration is a list of
//! [`Stroke`]s (move the hand to a waypoint, press the gripper button, keep still), timed by
//! the teacher's hand; [`teach`] runs it in a scene after the robot's home routine and returns
//! the recording trimmed to the demonstration.

use nalgebra::{UnitQuaternion, Vector3};

use super::error::TaskError;
use crate::execution::{Flow, Session, SessionParams, SessionResult};
use crate::mujoco::Model;
use crate::policy::{ArmDemo, Recording};
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::{Action, ActionKind, HandParams, Person, Teacher, Waypoint};

/// A step of a demonstration as the teacher plans it: move the hand to a waypoint, or press
/// the gripper button and wait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stroke {
    /// Drag the end-effector to this waypoint.
    Move(Waypoint),
    /// Command this gripper width, then keep still for `dwell_s`.
    Gripper {
        /// Opening, m.
        width: f64,
        /// s.
        dwell_s: f64,
    },
    /// Keep still, s.
    Dwell(f64),
    /// From here, squeeze along the unit axis (world) with this force, N
    /// ([`ActionKind::Squeeze`]); `None` ends the squeeze.
    Squeeze(Option<(Vector3<f64>, f64)>),
}

/// Ramp of a squeeze in and out, s.
const SQUEEZE_RAMP_S: f64 = 0.3;

/// Shortest segment of a demonstration path, s (TimedPath's minimum).
const MIN_SEGMENT_S: f64 = 0.3;

/// The teacher's actions that demonstrate `strokes` on arm `arm` from `from`, starting at
/// `start_s`; returns the actions and the time the demonstration ends.
pub fn demonstration_actions(
    teacher: &Teacher,
    arm: usize,
    from: Vector3<f64>,
    start_s: f64,
    strokes: &[Stroke],
) -> (Vec<Action>, f64) {
    let mut waypoints: Vec<Waypoint> = Vec::new();
    let mut grippers: Vec<(usize, f64)> = Vec::new();
    // Squeezes: where each starts (waypoint index), its axis and force, and where it ends.
    let mut squeezes: Vec<(usize, Vector3<f64>, f64, Option<usize>)> = Vec::new();
    let mut last = Waypoint {
        pos: from,
        rot: None,
    };
    for s in strokes {
        match *s {
            Stroke::Move(w) => {
                waypoints.push(w);
                last = w;
            }
            Stroke::Gripper { width, dwell_s } => {
                grippers.push((waypoints.len(), width));
                for _ in 0..(dwell_s / MIN_SEGMENT_S).ceil() as usize {
                    waypoints.push(last);
                }
            }
            Stroke::Dwell(d) => {
                for _ in 0..(d / MIN_SEGMENT_S).ceil() as usize {
                    waypoints.push(last);
                }
            }
            Stroke::Squeeze(Some((axis, force))) => {
                squeezes.push((waypoints.len(), axis, force, None))
            }
            Stroke::Squeeze(None) => {
                if let Some(s) = squeezes.last_mut() {
                    s.3.get_or_insert(waypoints.len());
                }
            }
        }
    }
    let end = start_s + teacher.demonstration_time(from, &waypoints);
    // The gripper keeps its last command a little past the end of the demonstration.
    let mut actions: Vec<Action> = grippers
        .iter()
        .map(|&(k, width)| Action {
            arm,
            start_s: start_s + teacher.demonstration_time(from, &waypoints[..k]),
            end_s: end + 1.0,
            kind: ActionKind::Gripper { width },
        })
        .collect();
    let at = |k: usize| start_s + teacher.demonstration_time(from, &waypoints[..k]);
    for &(k, axis, force, stop) in &squeezes {
        actions.push(Action {
            arm,
            start_s: at(k),
            end_s: stop.map_or(end, at),
            kind: ActionKind::Squeeze {
                axis,
                force,
                ramp_s: SQUEEZE_RAMP_S,
            },
        });
    }
    actions.push(Action {
        arm,
        start_s,
        end_s: end,
        kind: ActionKind::Demonstrate { waypoints },
    });
    (actions, end)
}

/// A teacher with speed and tremor drawn from `rng`, its speed scaled by `speed_scale`: the
/// hand of `person` (their eyes and their pace, [`Teacher::with_person`]) if there is one.
pub fn teacher(
    rng: &mut Rng,
    hand: HandParams,
    speed_scale: f64,
    person: Option<&Person>,
) -> Teacher {
    let mut t = Teacher::new(hand, Vec::new(), rng);
    t.hand.speed *= speed_scale;
    match person {
        Some(p) => t.with_person(*p, rng),
        None => t,
    }
}

/// A world pose: position, m, and orientation.
pub type Pose = (Vector3<f64>, UnitQuaternion<f64>);

/// Kinesthetic teaching in `model`: the arms first go to `home` (the robot's home routine),
/// then the teacher demonstrates `strokes[i]` on every arm i that has some (both at once if
/// both have), after `setup` has arranged the scene. Returns the recording of the
/// demonstrated arms, trimmed to the demonstration, and the session's result.
pub fn teach(
    model: &Model,
    params: &SessionParams,
    teacher: Teacher,
    home: [Option<Pose>; 2],
    strokes: [Option<&[Stroke]>; 2],
    setup: impl FnOnce(&mut Session) -> Result<(), TaskError>,
) -> Result<(Recording, SessionResult), TaskError> {
    let together = [Some(0.0), Some(0.0)];
    let strokes = [0, 1].map(|i| strokes[i].zip(together[i]));
    teach_watched(model, params, teacher, home, strokes, setup, |_| {})
}

/// [`teach`] with each arm's strokes starting a delay after the demonstration starts
/// (`strokes[i]`: the strokes and the delay, s; a sequence of two arms in one demonstration,
/// as a person who hands an object from one arm to the other demonstrates it), and `watch`
/// seeing every observation of the session (a judge of the demonstration).
pub fn teach_watched(
    model: &Model,
    params: &SessionParams,
    mut teacher: Teacher,
    home: [Option<Pose>; 2],
    strokes: [Option<(&[Stroke], f64)>; 2],
    setup: impl FnOnce(&mut Session) -> Result<(), TaskError>,
    mut watch: impl FnMut(&crate::teacher::Observation),
) -> Result<(Recording, SessionResult), TaskError> {
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![None, None],
        Teacher::idle(),
        params.clone(),
    )?;
    session.move_to(&home)?;
    setup(&mut session)?;
    let start_s = 0.2;
    let mut end = start_s;
    for (arm, s) in strokes.iter().enumerate() {
        if let Some((s, delay_s)) = s {
            let from = session.plant().states()[arm].pos;
            let (actions, e) = demonstration_actions(&teacher, arm, from, start_s + delay_s, s);
            for a in actions {
                teacher.push(a);
            }
            end = end.max(e);
        }
    }
    // The recording stops when the demonstration ends; the session a moment later. A person
    // who slows down (their comfort force) ends later than planned.
    session.teacher = teacher;
    let result = session.run_with(|obs, teacher, _| {
        watch(obs);
        end = teacher.demonstration_end().unwrap_or(end).max(end);
        if obs.t_s >= end + 0.3 {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })?;
    let arms = Side::BOTH
        .iter()
        .zip(&result.recording.arms)
        .zip(strokes)
        .filter_map(|((side, (_, demo)), s)| s.map(|_| (*side, demo.window(start_s, end))))
        .collect();
    Ok((Recording { arms }, result))
}

/// Both arms' demonstrations of a recording, left then right.
pub fn both(rec: &Recording) -> Result<[ArmDemo; 2], TaskError> {
    let get = |side| rec.arm(side).cloned().ok_or(TaskError::MissingArm { side });
    Ok([get(Side::Left)?, get(Side::Right)?])
}
