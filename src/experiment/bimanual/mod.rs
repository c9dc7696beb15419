//! The paper's three dual-arm experiments (§V-A–C) in simulation, with the simulated teacher:
//! [`crate_async`] (separate demonstrations synchronised by corrections), [`crate_sync`] (one
//! bimanual demonstration, reshaped for a higher crate) and [`handover`] (gripper hand-over
//! with drag-to-restart).
//!
//! Protocol (paper §V): per trial, its own teaching and corrections from a seed (teacher speed
//! and tremor, object start pose ± 1 cm), then several executions of the final policy, each
//! with the object put back by hand (± 1 cm). The metric is the final object position against
//! the final correction round's; an execution succeeds when the object ends within 5 cm of it.

pub mod crate_async;
pub mod crate_sync;
pub mod handover;
mod report;

pub use report::{write_experiment, ExecutionRecord, ExperimentReport, TrialOutcome, TrialRecord};

use nalgebra::{UnitQuaternion, Vector3};

use crate::execution::{Flow, Session, SessionParams, SessionResult};
use crate::mujoco::{BodyId, MjError, Model};
use crate::policy::{ArmDemo, Recording};
use crate::scene::{Side, CRATE_PICK_X, CRATE_PLACE_X, CRATE_SIZE};
use crate::teacher::{Action, ActionKind, HandParams, Teacher, Waypoint};

use super::seed::Rng;

/// Sizes, seed and logging of a run of one experiment (paper: 5 trials × 5 executions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunSize {
    pub trials: usize,
    pub executions: usize,
    pub seed: u64,
    /// Rate of the per-execution time series, Hz.
    pub log_rate_hz: f64,
}

impl RunSize {
    /// `base` with this run's log rate.
    pub fn session(&self, base: &SessionParams) -> SessionParams {
        SessionParams {
            log_rate_hz: self.log_rate_hz,
            ..base.clone()
        }
    }
}

impl Default for RunSize {
    fn default() -> RunSize {
        RunSize {
            trials: 5,
            executions: 5,
            seed: 0,
            log_rate_hz: 50.0,
        }
    }
}

/// Problems of a dual-arm experiment.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error(transparent)]
    Engine(#[from] MjError),
    #[error("{0}")]
    Setup(String),
}

impl From<crate::Error> for TaskError {
    fn from(e: crate::Error) -> TaskError {
        TaskError::Setup(e.to_string())
    }
}

/// The success radius around the reference object position, m (issue: 5 cm).
pub const SUCCESS_RADIUS_M: f64 = 0.05;

/// A uniform offset in the horizontal plane within ± `half` m on x and y.
pub fn jitter(rng: &mut Rng, half: f64) -> Vector3<f64> {
    Vector3::new(
        rng.uniform_in(-half, half),
        rng.uniform_in(-half, half),
        0.0,
    )
}

/// Moves the free body whose free joint is `joint` to `pos` (upright, at rest) and refreshes
/// the arm states.
pub fn place_free_body(
    session: &mut Session,
    joint: &str,
    pos: Vector3<f64>,
) -> Result<(), TaskError> {
    let model = session.robot.data.model();
    let j = model
        .joint(joint)
        .map_err(|e| TaskError::Setup(e.to_string()))?;
    let (qa, va) = (model.joint_qpos_adr(j), model.joint_dof_adr(j));
    let qpos = session.robot.data.qpos_mut();
    qpos[qa..qa + 3].copy_from_slice(pos.as_slice());
    qpos[qa + 3..qa + 7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    session.robot.data.qvel_mut()[va..va + 6].fill(0.0);
    session.robot.refresh()?;
    Ok(())
}

/// A step of a demonstration as the teacher plans it: move the hand to a waypoint, or press
/// the gripper button and wait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stroke {
    Move(Waypoint),
    /// Command this gripper width, then keep still for `dwell_s`.
    Gripper {
        width: f64,
        dwell_s: f64,
    },
    /// Keep still, s.
    Dwell(f64),
}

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
    actions.push(Action {
        arm,
        start_s,
        end_s: end,
        kind: ActionKind::Demonstrate { waypoints },
    });
    (actions, end)
}

/// A teacher with speed and tremor drawn from `rng`, its speed scaled by `speed_scale`.
pub fn teacher(rng: &mut Rng, hand: HandParams, speed_scale: f64) -> Teacher {
    let mut t = Teacher::new(hand, Vec::new(), rng);
    t.hand.speed *= speed_scale;
    t
}

/// A world pose: position, m, and orientation.
pub type Pose = (Vector3<f64>, UnitQuaternion<f64>);

/// Kinesthetic teaching in `model`: the arms first go to `home` (the robot's home routine),
/// then the teacher demonstrates `strokes[i]` on every arm i that has some (both at once if
/// both have), after `setup` has arranged the scene. Returns the recording of the
/// demonstrated arms, trimmed to the demonstration.
pub fn teach(
    model: &Model,
    params: &SessionParams,
    mut teacher: Teacher,
    home: [Option<Pose>; 2],
    strokes: [Option<&[Stroke]>; 2],
    setup: impl FnOnce(&mut Session) -> Result<(), TaskError>,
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
        if let Some(s) = s {
            let from = session.robot.states()[arm].pos;
            let (actions, e) = demonstration_actions(&teacher, arm, from, start_s, s);
            for a in actions {
                teacher.push(a);
            }
            end = end.max(e);
        }
    }
    // The recording stops when the demonstration ends; the session a moment later.
    session.teacher = teacher;
    let result = session.run_with(|_, t| {
        if t >= end + 0.3 {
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

/// The crate task's geometry, for watching its phases: where the crate starts, where it is
/// placed (x), and how high it is lifted, world frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrateTask {
    pub pick: Vector3<f64>,
    pub place_x: f64,
    pub lift: f64,
}

/// The phases of the crate task an arm goes through, in order.
pub const EVENTS: [&str; 5] = ["reach", "lifted", "carried", "lowered", "left"];

/// What a [`Watch`] saw during an execution.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Per arm: when it completed each of [`EVENTS`] (session time, s).
    pub events: [[Option<f64>; 5]; 2],
    /// Per arm: the height of its end-effector when it reached the object, m.
    pub reach_z: [Option<f64>; 2],
    /// Object position at the start and at the end, world frame, m.
    pub object_start: Vector3<f64>,
    pub object_end: Vector3<f64>,
    /// Largest slip of the object down relative to the end-effectors while lifted, m.
    pub max_slip_m: f64,
    /// Session time at the end, s.
    pub duration_s: f64,
}

impl Observed {
    /// Per arm: the first time its end-effector reached the object, s.
    pub fn reach_s(&self) -> [Option<f64>; 2] {
        [self.events[0][0], self.events[1][0]]
    }

    /// Per arm: when it let go of the object, s.
    pub fn leave_s(&self) -> [Option<f64>; 2] {
        [self.events[0][4], self.events[1][4]]
    }
}

/// Watches the object and the end-effectors during a session (the crate experiments).
pub struct Watch {
    body: BodyId,
    task: CrateTask,
    /// Object half-sizes, m.
    half: [f64; 3],
    /// "Reached": end-effector within this distance of the object's face, m.
    reach_tol_m: f64,
    seen: Observed,
    /// Object height minus the mean end-effector height when it was first lifted, m.
    grip_offset: Option<f64>,
    /// Per arm: its y where it reached the crate, m.
    reach_y: [Option<f64>; 2],
}

impl Watch {
    pub fn new(session: &Session, object: &str, task: CrateTask) -> Result<Watch, TaskError> {
        let model = session.robot.data.model();
        let body = model
            .body(object)
            .map_err(|e| TaskError::Setup(e.to_string()))?;
        let p = Vector3::from(session.robot.data.body_pos(body));
        Ok(Watch {
            body,
            task,
            half: CRATE_SIZE.map(|v| v / 2.0),
            reach_tol_m: 0.01,
            seen: Observed {
                events: [[None; 5]; 2],
                reach_z: [None; 2],
                object_start: p,
                object_end: p,
                max_slip_m: 0.0,
                duration_s: 0.0,
            },
            grip_offset: None,
            reach_y: [None; 2],
        })
    }

    /// Whether arm i has completed phase `k` of the task now.
    fn phase_done(&self, session: &Session, i: usize, k: usize, c: &Vector3<f64>) -> bool {
        let p = session.robot.states()[i].pos;
        let sy = Side::BOTH[i].y_sign();
        // Outside the crate's face on the arm's side, m (negative: pressed into it).
        let out = sy * (p.y - c.y) - self.half[1];
        let task = &self.task;
        match k {
            0 => {
                out < self.reach_tol_m
                    && (p.x - c.x).abs() < self.half[0]
                    && (p.z - c.z).abs() < self.half[2]
            }
            1 => p.z >= task.pick.z + 0.5 * task.lift,
            2 => (p.x - task.place_x) <= 0.2 * (task.pick.x - task.place_x),
            3 => p.z <= task.pick.z + 0.2 * task.lift,
            // Moved 3 cm outwards from where it reached the crate.
            _ => self.reach_y[i].is_some_and(|y0| sy * (p.y - y0) > 0.03),
        }
    }

    /// Called after every step.
    pub fn step(&mut self, session: &Session, t: f64) {
        let c = Vector3::from(session.robot.data.body_pos(self.body));
        for i in 0..2 {
            if let Some(k) = self.seen.events[i].iter().position(Option::is_none) {
                if self.phase_done(session, i, k, &c) {
                    self.seen.events[i][k] = Some(t);
                    if k == 0 {
                        let p = session.robot.states()[i].pos;
                        self.reach_y[i] = Some(p.y);
                        self.seen.reach_z[i] = Some(p.z);
                    }
                }
            }
        }
        let lift = c.z - self.seen.object_start.z;
        let ee_z = 0.5 * (session.robot.states()[0].pos.z + session.robot.states()[1].pos.z);
        if lift > 0.02 {
            let offset = c.z - ee_z;
            let o0 = *self.grip_offset.get_or_insert(offset);
            self.seen.max_slip_m = self.seen.max_slip_m.max(o0 - offset);
        }
        self.seen.object_end = c;
        self.seen.duration_s = t;
    }

    pub fn observed(&self) -> Observed {
        self.seen.clone()
    }
}

/// The plate orientation that faces the crate from side `side`: its normal (the flange z axis)
/// along ∓y for the arm on ±y.
pub fn plate_facing(side: Side) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(side.y_sign() * std::f64::consts::FRAC_PI_2, 0.0, 0.0)
}

/// The time between the two arms reaching the object, s (right minus left), if both did.
pub fn reach_gap(o: &Observed) -> Option<f64> {
    match o.reach_s() {
        [Some(l), Some(r)] => Some(r - l),
        _ => None,
    }
}

/// Runs the policies in `demos` (left, right) on `model` with `teacher`, the object at
/// `object_pos` (its free joint `joint`), watched by a [`Watch`].
pub fn execute(
    model: &Model,
    params: &SessionParams,
    demos: [ArmDemo; 2],
    teacher: Teacher,
    object: (&str, &str, Vector3<f64>),
    task: CrateTask,
) -> Result<(SessionResult, Observed), TaskError> {
    let [l, r] = demos;
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![Some(l), Some(r)],
        teacher,
        params.clone(),
    )?;
    let (body, joint, pos) = object;
    place_free_body(&mut session, joint, pos)?;
    let mut watch = Watch::new(&session, body, task)?;
    let result = session.run_with(|s, t| {
        watch.step(s, t);
        Flow::Default
    })?;
    Ok((result, watch.observed()))
}

/// Arm `arm`'s executed end-effector path: (session time, s; world position, m), at the
/// policy rate (independent of the log rate).
pub fn executed_path(result: &SessionResult, arm: Side) -> Vec<(f64, Vector3<f64>)> {
    result.paths.get(arm.index()).cloned().unwrap_or_default()
}

/// One execution of the crate task and what it gave.
pub struct CrateRun {
    pub result: SessionResult,
    pub seen: Observed,
}

/// The crate body and its free joint in the crate scenes.
pub const CRATE_BODY: (&str, &str) = ("crate", "crate_free");

/// Runs `demos` in a crate scene with the crate put at `crate_pos` (the task placing it
/// `CRATE_PLACE_X − CRATE_PICK_X` along x after a [`CRATE_LIFT_M`] lift).
pub fn run_crate(
    model: &Model,
    params: &SessionParams,
    demos: &[ArmDemo; 2],
    teacher: Teacher,
    crate_pos: Vector3<f64>,
) -> Result<CrateRun, TaskError> {
    let task = CrateTask {
        pick: crate_pos,
        place_x: crate_pos.x + CRATE_PLACE_X - CRATE_PICK_X,
        lift: CRATE_LIFT_M,
    };
    let (result, seen) = execute(
        model,
        params,
        demos.clone(),
        teacher,
        (CRATE_BODY.0, CRATE_BODY.1, crate_pos),
        task,
    )?;
    Ok(CrateRun { result, seen })
}

/// The executions of a crate trial's final policy: for each, the crate put back by hand at
/// `nominal` ± `jitter_m` (from (seed, `experiment`/execution, trial, j)), one run, its time
/// series and its record against `reference`.
#[allow(clippy::too_many_arguments)]
pub fn crate_executions(
    out: &mut TrialOutcome,
    model: &Model,
    params: &SessionParams,
    policy: &[ArmDemo; 2],
    nominal: Vector3<f64>,
    jitter_m: f64,
    reference: Vector3<f64>,
    size: &RunSize,
) -> Result<(), TaskError> {
    let trial = out.trial.trial;
    let stream = format!("{}/execution", out.experiment);
    for j in 0..size.executions {
        let mut rng = Rng::for_unit(size.seed, &stream, (trial * 1000 + j) as u64);
        let offset = jitter(&mut rng, jitter_m);
        let r = run_crate(model, params, policy, Teacher::idle(), nominal + offset)?;
        out.execution_log(j, &r.result.log);
        out.executions.push(ExecutionRecord::new(
            trial,
            j,
            offset,
            &r.seen,
            reference.into(),
            reach_gap(&r.seen),
        ));
    }
    Ok(())
}

/// How high the crate is lifted, m.
pub const CRATE_LIFT_M: f64 = 0.15;

/// Both arms' demonstrations of a recording, left then right.
pub fn both(rec: &Recording) -> Result<[ArmDemo; 2], TaskError> {
    let get = |side| {
        rec.arm(side)
            .cloned()
            .ok_or_else(|| TaskError::Setup(format!("the recording has no {} arm", side.name())))
    };
    Ok([get(Side::Left)?, get(Side::Right)?])
}

/// The three experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Experiment {
    CrateAsync,
    CrateSync,
    Handover,
}

impl Experiment {
    pub const ALL: [Experiment; 3] = [
        Experiment::CrateAsync,
        Experiment::CrateSync,
        Experiment::Handover,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Experiment::CrateAsync => "crate_async",
            Experiment::CrateSync => "crate_sync",
            Experiment::Handover => "handover",
        }
    }

    pub fn from_name(name: &str) -> Option<Experiment> {
        Experiment::ALL.into_iter().find(|e| e.name() == name)
    }

    /// The paper's final object error, mean and std, m (§V-A, V-B, V-C).
    pub fn paper(self) -> (f64, f64) {
        match self {
            Experiment::CrateAsync => crate_async::PAPER_ERROR_M,
            Experiment::CrateSync => crate_sync::PAPER_ERROR_M,
            Experiment::Handover => handover::PAPER_ERROR_M,
        }
    }

    fn title(self) -> &'static str {
        match self {
            Experiment::CrateAsync => "asynchronous crate picking (Fig. 7)",
            Experiment::CrateSync => "crate reshaped for a higher crate (Fig. 8)",
            Experiment::Handover => "hand-over (Fig. 9)",
        }
    }

    /// The exact parameters, for the manifest.
    pub fn parameters(self, size: &RunSize) -> serde_json::Value {
        let specific = match self {
            Experiment::CrateAsync => serde_json::to_value(crate_async::AsyncParams::default()),
            Experiment::CrateSync => serde_json::to_value(crate_sync::SyncParams::default()),
            Experiment::Handover => serde_json::to_value(handover::HandoverParams::default()),
        }
        .unwrap_or(serde_json::Value::Null);
        serde_json::json!({
            "size": size,
            "success_radius_m": SUCCESS_RADIUS_M,
            "experiment": specific,
        })
    }
}

/// The scenes of the experiments, generated from [`crate::scene::SceneParams`] (the files
/// under `models/` are the same text).
pub struct Scenes {
    pub crate_low: Model,
    pub crate_high: Model,
    pub handover: Model,
}

impl Scenes {
    pub fn build() -> Result<Scenes, TaskError> {
        use crate::scene::SceneParams;
        let load = |p: SceneParams| Model::from_xml_str(&p.to_mjcf());
        Ok(Scenes {
            crate_low: load(SceneParams::crate_scene())?,
            crate_high: load(SceneParams::crate_high())?,
            handover: load(SceneParams::handover())?,
        })
    }
}

/// Trial `trial` of `experiment`.
pub fn run_trial(
    experiment: Experiment,
    scenes: &Scenes,
    size: &RunSize,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    match experiment {
        Experiment::CrateAsync => crate_async::run_trial(
            &scenes.crate_low,
            &crate_async::AsyncParams::default(),
            size,
            trial,
        ),
        Experiment::CrateSync => crate_sync::run_trial(
            &crate_sync::Scenes {
                low: &scenes.crate_low,
                high: &scenes.crate_high,
            },
            &crate_sync::SyncParams::default(),
            size,
            trial,
        ),
        Experiment::Handover => handover::run_trial(
            &scenes.handover,
            &handover::HandoverParams::default(),
            size,
            trial,
        ),
    }
}

/// The report of an experiment from its trials (in trial order).
pub fn report(
    experiment: Experiment,
    size: &RunSize,
    outcomes: Vec<TrialOutcome>,
) -> ExperimentReport {
    ExperimentReport {
        name: experiment.name().to_owned(),
        outcomes,
        paper: experiment.paper(),
        params: experiment.parameters(size),
        figure_title: experiment.title().to_owned(),
        figure_solid: match experiment {
            // Fig. 7: the synchronised execution against the separate demonstrations.
            Experiment::CrateAsync => "execution_0",
            // Fig. 8: the reshaping round, with the teacher's push.
            Experiment::CrateSync => "correction_1",
            // Fig. 9: the repeated executions with the drags back to the start.
            Experiment::Handover => "executions",
        }
        .to_owned(),
    }
}

/// Runs every trial of `experiment` on `jobs` threads (the outcome does not depend on it),
/// calling `done(trial)` as each finishes.
pub fn run(
    experiment: Experiment,
    scenes: &Scenes,
    size: &RunSize,
    jobs: usize,
    done: &(dyn Fn(usize) + Sync),
) -> Result<ExperimentReport, TaskError> {
    let outcomes = super::parallel::map_indexed(size.trials, jobs, |k| {
        let r = run_trial(experiment, scenes, size, k);
        done(k);
        r
    });
    let outcomes = outcomes.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(report(experiment, size, outcomes))
}
