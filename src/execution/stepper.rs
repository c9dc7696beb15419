//! [`Stepper`]: the simulation driven from outside, one policy step at a time, as a Gymnasium
//! environment or a learned policy needs it. Each step takes every arm's attractor (position,
//! orientation, gripper width, stiffness factor β) and runs the 1 kHz [`Cycle`] to the next
//! policy tick, with exactly the commands, coupling, gripper rule and tick times of a
//! [`Session`](super::Session) executing a policy: the same policy outputs give the same
//! simulation, bit for bit (tests/python.rs checks this against `simple execute`).
//!
//! A step's action is checked whole before anything is changed, so a refused action leaves
//! the simulation exactly as it was.

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};

use super::cycle::Cycle;
use super::params::{SessionError, SessionParams};
use super::scene_view::{self, follow, Followed};
use super::tick::{self, Grippers};
use crate::control::{ArmCommand, Controller, CouplingParams};
use crate::mujoco::{MjError, Model};
use crate::robot::{panda, Plant, Side};
use crate::teacher::Observation;

/// What one arm is commanded for one policy step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmAction {
    /// The attractor, world frame, m.
    pub pos: Vector3<f64>,
    /// Its orientation, world frame.
    pub rot: UnitQuaternion<f64>,
    /// The gripper width, m, within the hand's opening (the session's rule applies: binary
    /// below the grasp threshold); ignored for an arm without a gripper.
    pub gripper_m: f64,
    /// Eq. 15's stiffness factor β ∈ [0, 1] (1: the nominal stiffness; SIMPLe lowers it with
    /// the policy's uncertainty).
    pub beta: f64,
}

impl ArmAction {
    /// An action from 8 numbers, the layout of one arm in a Gymnasium action (position 3,
    /// quaternion w, x, y, z 4, gripper 1), and β. The quaternion need not be unit (it is
    /// normalised), but it must be finite and not near zero; the gripper width is clamped to
    /// the hand's opening.
    pub fn from_slice(v: &[f64], beta: f64) -> Result<ArmAction, ActionError> {
        let [x, y, z, qw, qx, qy, qz, g] = <[f64; 8]>::try_from(v)
            .map_err(|_| ActionError(format!("an arm's action has 8 numbers, not {}", v.len())))?;
        if let Some(bad) = v.iter().find(|a| !a.is_finite()) {
            return Err(ActionError(format!(
                "the action holds {bad}, not a finite number"
            )));
        }
        let q = Quaternion::new(qw, qx, qy, qz);
        if q.norm() < 1e-6 {
            return Err(ActionError(format!(
                "the action's quaternion ({qw}, {qx}, {qy}, {qz}) has no direction"
            )));
        }
        if !(0.0..=1.0).contains(&beta) {
            return Err(ActionError(format!(
                "the stiffness factor β must be in [0, 1], not {beta}"
            )));
        }
        Ok(ArmAction {
            pos: Vector3::new(x, y, z),
            rot: UnitQuaternion::from_quaternion(q),
            // Within the Panda hand's opening: an action from outside can hold anything.
            gripper_m: g.clamp(0.0, panda::GRIPPER_MAX_OPENING),
            beta,
        })
    }
}

/// An action the stepper refuses (nothing was changed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("bad action: {0}")]
pub struct ActionError(pub String);

/// Why a step did not happen.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// The action was refused before anything changed.
    #[error(transparent)]
    Action(#[from] ActionError),
    /// MuJoCo failed or went unstable: the data is poisoned until the next reset.
    #[error(transparent)]
    Engine(#[from] MjError),
}

/// Both arms of a scene driven one policy step at a time.
pub struct Stepper<'m> {
    cycle: Cycle<'m>,
    params: SessionParams,
    object: Option<Followed>,
    /// Per body of the model: the arm it belongs to, if any.
    body_arm: Vec<Option<usize>>,
    obs: Observation,
    /// The grippers' set points (the grasp rule, the gripper's speed).
    grippers: Grippers,
    /// Control cycles since the episode began (after the approach).
    cycles: usize,
    /// Episode time of the next policy tick, s (accumulated as the session does).
    next_tick: f64,
    /// Simulation time when the episode began, s.
    start_time: f64,
}

impl<'m> Stepper<'m> {
    /// Both arms of `model` (left, right) from its "ready" keyframe, holding where they
    /// start, with the session parameters `params` (controller, coupling, rate, gripper rule,
    /// approach and the followed object).
    pub fn new(model: &'m Model, params: SessionParams) -> Result<Stepper<'m>, SessionError> {
        let controller = Controller::new(
            2,
            params.impedance,
            params
                .coupling
                .unwrap_or(CouplingParams::with_stiffness(0.0)),
            model.timestep(),
        );
        let cycle = Cycle::new(model, &Side::BOTH, controller)?;
        let object = params
            .object
            .as_deref()
            .map(|name| follow(model, name))
            .transpose()?;
        let body_arm = scene_view::body_arms(model, &Side::BOTH);
        let grippers = Grippers::new(2, &params);
        let mut s = Stepper {
            cycle,
            params,
            object,
            body_arm,
            obs: Observation::for_arms(2),
            grippers,
            cycles: 0,
            next_tick: 0.0,
            start_time: 0.0,
        };
        s.observe(0.0);
        Ok(s)
    }

    /// Puts the followed object at `pos` (world, m), upright, turned by `yaw` rad about z, at
    /// rest, as [`Session::place_object`](super::Session::place_object) does.
    pub fn place_object(&mut self, pos: Vector3<f64>, yaw: f64) -> Result<(), MjError> {
        if scene_view::place(self.cycle.plant_mut(), self.object, pos, yaw)? {
            self.observe(self.obs.t_s);
        }
        Ok(())
    }

    /// Holding `pos`, `rot` with the nominal stiffness, nullspace at arm `i`'s posture now.
    fn hold_command(&self, i: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) -> ArmCommand {
        self.params.hold_command(self.cycle.q(i), pos, rot)
    }

    /// Moves the arms to `targets` (None: hold where it is) as a session's approach does,
    /// uncoupled, until both are within the approach tolerance and at rest for 0.2 s or the
    /// approach timeout; then both hold where they are and the episode starts (time 0, the
    /// first policy tick due). Returns whether the arms settled.
    pub fn approach(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>; 2],
    ) -> Result<bool, MjError> {
        scene_view::aim(&mut self.cycle, &self.params, targets);
        let dt = self.cycle.dt();
        let steps = (self.params.approach_timeout_s / dt) as usize;
        let settle_steps = (0.2 / dt) as usize;
        let mut settled = 0usize;
        let mut done = targets.iter().all(Option::is_none);
        if !done {
            for _ in 0..steps {
                self.cycle.step()?;
                settled = if self.arms_at_their_goals() {
                    settled + 1
                } else {
                    0
                };
                if settled > settle_steps {
                    done = true;
                    break;
                }
            }
        }
        for i in 0..2 {
            let s = &self.cycle.states()[i];
            *self.cycle.command_mut(i) = self.hold_command(i, s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        self.cycles = 0;
        self.next_tick = 0.0;
        self.start_time = self.cycle.time();
        self.observe(0.0);
        Ok(done)
    }

    /// Whether every arm is within the approach tolerance of its goal and at rest.
    fn arms_at_their_goals(&self) -> bool {
        scene_view::at_goals(&self.cycle, &self.params)
    }

    /// One policy step: commands both arms as a session's policy tick does (the attractor,
    /// β, the nominal stiffness, the nullspace at the posture now, the gripper rule, the
    /// coupling from the two goals) and runs the control cycles up to the next tick, calling
    /// `each_cycle` with what a person sees after every 1 ms cycle.
    pub fn step(
        &mut self,
        actions: &[ArmAction; 2],
        mut each_cycle: impl FnMut(&Observation),
    ) -> Result<(), MjError> {
        for (i, a) in actions.iter().enumerate() {
            tick::follow(&mut self.cycle, &self.params, i, a.pos, a.rot, a.beta);
            let width = self.grippers.width(a.gripper_m);
            self.grippers.set(&mut self.cycle, i, width);
        }
        tick::couple(&mut self.cycle, &self.params);
        self.next_tick += 1.0 / self.params.rate_hz;
        let dt = self.cycle.dt();
        loop {
            self.grippers.ramp(&mut self.cycle, dt);
            self.cycle.step()?;
            self.cycles += 1;
            let t = self.cycles as f64 * dt;
            self.observe(t);
            each_cycle(&self.obs);
            if t + 0.5 * dt >= self.next_tick {
                return Ok(());
            }
        }
    }

    /// Arm `i`'s measured gripper width, m (0 for an arm without a gripper).
    pub fn gripper_measured(&self, i: usize) -> f64 {
        let plant = self.cycle.plant();
        plant.arms()[i]
            .gripper
            .map_or(0.0, |g| plant.data.actuator_length()[g.index()])
    }

    /// The followed object's pose: position (world, m) and quaternion (w, x, y, z, w ≥ 0);
    /// None if the session follows none.
    pub fn object_pose(&self) -> Option<([f64; 3], [f64; 4])> {
        let o = self.object?;
        let d = &self.cycle.plant().data;
        let q = d.body_quat(o.body);
        let s = if q[0] < 0.0 { -1.0 } else { 1.0 };
        Some((d.body_pos(o.body), q.map(|v| s * v)))
    }

    /// What a person sees now, from the state just stepped (the same views a session builds).
    fn observe(&mut self, t: f64) {
        scene_view::see(
            self.cycle.plant(),
            self.object,
            &self.body_arm,
            t,
            &mut self.obs,
        );
    }

    /// What a person sees now.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// Episode time (since the approach ended), s.
    pub fn episode_time(&self) -> f64 {
        self.cycles as f64 * self.cycle.dt()
    }

    /// Simulation time, s (approach included: a session log's `t_s`).
    pub fn time(&self) -> f64 {
        self.cycle.time()
    }

    /// Simulation time when the episode began, s.
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// The control cycle (plant, states, commands and torques of the last cycle).
    pub fn cycle(&self) -> &Cycle<'m> {
        &self.cycle
    }

    /// The plant (its data, for rendering).
    pub fn plant(&self) -> &Plant<'m> {
        self.cycle.plant()
    }

    /// The world pose of arm `i`'s base (the frame of its demonstrations).
    pub fn base(&self, i: usize) -> Isometry3<f64> {
        let plant = self.cycle.plant();
        let b = plant.arms()[i].base;
        let (p, q) = (plant.data.body_pos(b), plant.data.body_quat(b));
        Isometry3::from_parts(
            Vector3::from(p).into(),
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        )
    }

    /// The parameters.
    pub fn params(&self) -> &SessionParams {
        &self.params
    }
}
