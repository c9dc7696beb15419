//! The crate task of §V-A and §V-B: its geometry, a [`Watch`] that follows the crate and the
//! plates through the task's phases (reach, lifted, carried, lowered, left) and measures the
//! slip in the grasp, and the executions of a trial's final policy with the crate put back by
//! hand each time.

use nalgebra::{UnitQuaternion, Vector3};

use super::objects::{jitter, place_free_body};
use super::report::{ExecutionRecord, TrialOutcome};
use super::TaskError;
use crate::execution::{Flow, Session, SessionParams, SessionResult};
use crate::experiment::config::Protocol;
use crate::mujoco::{BodyId, Model};
use crate::policy::{ArmDemo, Recording};
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::{CRATE_PICK_X, CRATE_PLACE_X};
use crate::teacher::Teacher;

/// How high the crate is lifted, m.
pub const CRATE_LIFT_M: f64 = 0.15;

/// The crate body and its free joint in the crate scenes.
pub const CRATE_BODY: (&str, &str) = ("crate", "crate_free");

/// The crate task's geometry, for watching its phases: where the crate starts, where it is
/// placed (x), and how high it is lifted, world frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrateTask {
    /// Where the crate starts.
    pub pick: Vector3<f64>,
    /// Where it is placed, x.
    pub place_x: f64,
    /// How high it is lifted.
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
    /// Object position at the start, world frame, m.
    pub object_start: Vector3<f64>,
    /// ... and at the end.
    pub object_end: Vector3<f64>,
    /// Largest slip of the object down relative to the end-effectors while lifted, m.
    pub max_slip_m: f64,
    /// Session time at the end, s.
    pub duration_s: f64,
}

impl Observed {
    /// Nothing seen yet, the object at `start`.
    pub fn at_rest(start: Vector3<f64>) -> Observed {
        Observed {
            events: [[None; 5]; 2],
            reach_z: [None; 2],
            object_start: start,
            object_end: start,
            max_slip_m: 0.0,
            duration_s: 0.0,
        }
    }

    /// Per arm: the first time its end-effector reached the object, s.
    pub fn reach_s(&self) -> [Option<f64>; 2] {
        [self.events[0][0], self.events[1][0]]
    }

    /// Per arm: when it let go of the object, s.
    pub fn leave_s(&self) -> [Option<f64>; 2] {
        [self.events[0][4], self.events[1][4]]
    }
}

/// Watches the object and the end-effectors during a session (the crate studies).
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
    /// Watches body `object` of the session's scene through `task`.
    pub fn new(session: &Session, object: &str, task: CrateTask) -> Result<Watch, TaskError> {
        let data = &session.plant().data;
        let model = data.model();
        let body = model.body(object)?;
        let p = Vector3::from(data.body_pos(body));
        // The object's half-sizes, from its box geom in the scene.
        let half = model.geom_size(model.geom(&format!("{object}_geom"))?);
        Ok(Watch {
            body,
            task,
            half,
            reach_tol_m: 0.01,
            seen: Observed::at_rest(p),
            grip_offset: None,
            reach_y: [None; 2],
        })
    }

    /// Whether arm i has completed phase `k` of the task now.
    fn phase_done(&self, session: &Session, i: usize, k: usize, c: &Vector3<f64>) -> bool {
        let p = session.plant().states()[i].pos;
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
        let c = Vector3::from(session.plant().data.body_pos(self.body));
        for i in 0..2 {
            if let Some(k) = self.seen.events[i].iter().position(Option::is_none) {
                if self.phase_done(session, i, k, &c) {
                    self.seen.events[i][k] = Some(t);
                    if k == 0 {
                        let p = session.plant().states()[i].pos;
                        self.reach_y[i] = Some(p.y);
                        self.seen.reach_z[i] = Some(p.z);
                    }
                }
            }
        }
        let lift = c.z - self.seen.object_start.z;
        let states = session.plant().states();
        let ee_z = 0.5 * (states[0].pos.z + states[1].pos.z);
        if lift > 0.02 {
            let offset = c.z - ee_z;
            let o0 = *self.grip_offset.get_or_insert(offset);
            self.seen.max_slip_m = self.seen.max_slip_m.max(o0 - offset);
        }
        self.seen.object_end = c;
        self.seen.duration_s = t;
    }

    /// What it saw so far.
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

/// Arm `arm`'s executed end-effector path: (session time, s; world position, m), at the
/// policy rate (independent of the log rate).
pub fn executed_path(result: &SessionResult, arm: Side) -> Vec<(f64, Vector3<f64>)> {
    result.paths.get(arm.index()).cloned().unwrap_or_default()
}

/// One execution of the crate task and what it gave.
pub struct CrateRun {
    /// The session's result.
    pub result: SessionResult,
    /// What the watch saw.
    pub seen: Observed,
}

/// Runs `demos` (left, right) in a crate scene with the crate put at `crate_pos` (the task
/// placing it `CRATE_PLACE_X − CRATE_PICK_X` along x after a [`CRATE_LIFT_M`] lift).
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
    let [l, r] = demos.clone();
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![Some(l), Some(r)],
        teacher,
        params.clone(),
    )?;
    place_free_body(&mut session, CRATE_BODY.1, crate_pos)?;
    let mut watch = Watch::new(&session, CRATE_BODY.0, task)?;
    let result = session.run_with(|s, t| {
        watch.step(s, t);
        Flow::Default
    })?;
    Ok(CrateRun {
        result,
        seen: watch.observed(),
    })
}

/// The executions of a crate trial's final policy: for each, the crate put back by hand at
/// `nominal` ± `jitter_m` (from (seed, `<study>/execution`, trial, j)), one run, its time
/// series and its record against `reference`.
pub struct CrateExecutions<'a> {
    /// The study's name (names the random stream).
    pub study: &'a str,
    /// The scene.
    pub model: &'a Model,
    /// The session parameters.
    pub params: &'a SessionParams,
    /// The final policy, left and right.
    pub policy: &'a [ArmDemo; 2],
    /// The crate's nominal position.
    pub nominal: Vector3<f64>,
    /// How precisely it is put back, ± m on x and y.
    pub jitter_m: f64,
    /// The position each execution is measured against.
    pub reference: Vector3<f64>,
    /// The success radius, m.
    pub radius_m: f64,
}

impl CrateExecutions<'_> {
    /// Runs `size.executions` executions into `out`.
    pub fn run(&self, out: &mut TrialOutcome, size: &Protocol) -> Result<(), TaskError> {
        let trial = out.trial.trial;
        let stream = format!("{}/execution", self.study);
        for j in 0..size.executions {
            let mut rng = Rng::for_unit(size.seed, &stream, (trial * 1000 + j) as u64);
            let offset = jitter(&mut rng, self.jitter_m);
            let r = run_crate(
                self.model,
                self.params,
                self.policy,
                Teacher::idle(),
                self.nominal + offset,
            )?;
            out.execution_log(j, &r.result.log, size.time_series);
            out.executions.push(ExecutionRecord::new(
                (trial, j),
                offset,
                &r.seen,
                self.reference.into(),
                self.radius_m,
                reach_gap(&r.seen),
            ));
        }
        Ok(())
    }
}

/// Both arms' demonstrations of a recording, left then right.
pub fn both(rec: &Recording) -> Result<[ArmDemo; 2], TaskError> {
    let get = |side| rec.arm(side).cloned().ok_or(TaskError::MissingArm { side });
    Ok([get(Side::Left)?, get(Side::Right)?])
}
