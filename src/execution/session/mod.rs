//! [`Session`]: Algorithm 1 of the paper in co-simulation, for one or two arms with the
//! simulated teacher: passive teaching (the arm in teaching mode while the hand drags it),
//! active teaching (a correction: the hand pushes or holds an executing arm) and execution.
//!
//! Per arm ([`SessionArm`]), a pose + time-belief GGP runs at the recording rate (30 Hz) and
//! sets the attractor, its orientation and the gripper; the impedance controller runs at
//! 1 kHz in the [`Cycle`] with the attractor saturated and the stiffness regulated by σ
//! (eq. 15). Two arms can be coupled (eq. 16–17) with Δx_rel^des from their goals. Whatever
//! the arms do is recorded at the recording rate in each arm's base frame; in a correction
//! that recording is the new demonstration, as in the authors' system.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

mod motion;
mod observe;
mod record;
mod world;

pub use world::World;

use super::arm::SessionArm;
use super::cycle::Cycle;
use super::log::Phase;
use super::logger::Logger;
use super::params::{Flow, SessionError, SessionParams, SessionResult};
use super::policy::ArmPolicy;
use super::scene_view::{self, follow, Followed};
use super::tick::Grippers;
use crate::control::{Controller, CouplingParams, Mode};
use crate::mujoco::{MjError, Model};
use crate::policy::ArmDemo;
use crate::robot::{Plant, Side};
use crate::teacher::{Observation, Teacher};

/// What a session watches for its safety reflex ([`Session::watch_safety`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct SafetyWatch {
    /// A joint within this of either end of its range trips the reflex, rad.
    joint_margin_rad: f64,
}

/// One simulated scene with its arms, their policies and the teacher.
pub struct Session<'m> {
    cycle: Cycle<'m>,
    arms: Vec<SessionArm>,
    /// The simulated person.
    pub teacher: Teacher,
    params: SessionParams,
    object: Option<Followed>,
    /// Per body of the model: the arm (session index) it belongs to, if any.
    body_arm: Vec<Option<usize>>,
    /// What the person sees now (updated every step, allocated once).
    obs: Observation,
    log: Logger,
    /// The safety reflex's watch, if on.
    watch: Option<SafetyWatch>,
    /// The grippers' set points (the grasp rule, the gripper's speed).
    grippers: Grippers,
    /// The shared clock's time index ([`Clock::Shared`](crate::execution::Clock::Shared)).
    shared_index: usize,
}

impl<'m> Session<'m> {
    /// A session on `model` with the given arms; `demos[i]` is arm i's policy (None: the arm is
    /// only held or taught).
    pub fn new(
        model: &'m Model,
        sides: &[Side],
        demos: Vec<Option<ArmDemo>>,
        teacher: Teacher,
        params: SessionParams,
    ) -> Result<Session<'m>, SessionError> {
        let controller = Controller::new(
            sides.len(),
            params.impedance,
            params
                .coupling
                .unwrap_or(CouplingParams::with_stiffness(0.0)),
            model.timestep(),
        );
        let cycle = Cycle::new(model, sides, controller)?;
        let mut arms = Vec::with_capacity(sides.len());
        for (k, (&side, demo)) in sides.iter().zip(demos).enumerate() {
            let plant = cycle.plant();
            let base = plant.arms()[k].base;
            let p = plant.data.body_pos(base);
            let q = plant.data.body_quat(base);
            let base = Isometry3::from_parts(
                Vector3::from(p).into(),
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3])),
            );
            let policy = demo
                .map(|d| ArmPolicy::new(d, base, params.ggp))
                .transpose()
                .map_err(|source| SessionError::Policy { side, source })?;
            arms.push(SessionArm::new(side, base, policy));
        }
        let object = params
            .object
            .as_deref()
            .map(|name| follow(model, name))
            .transpose()?;
        let body_arm = scene_view::body_arms(model, sides);
        let log = Logger::new(params.log_rate_hz, model.timestep());
        let grippers = Grippers::new(sides.len(), &params);
        let mut session = Session {
            cycle,
            arms,
            teacher,
            params,
            object,
            body_arm,
            obs: Observation::for_arms(sides.len()),
            log,
            watch: None,
            grippers,
            shared_index: 0,
        };
        session.observe(0.0);
        Ok(session)
    }

    /// Runs the session: the approach (if any arm has a policy), then the execution with the
    /// teacher's script, until every policy has finished and the script is over.
    pub fn run(&mut self) -> Result<SessionResult, MjError> {
        self.run_with(|_, _, _| Flow::Default)
    }

    /// [`Session::run`] with a hook called after every control step with what the person
    /// sees then: it may add to the teacher's script or let go ([`Teacher::release`]), have
    /// the experimenter put the object down ([`World`]), and decide when the session ends.
    pub fn run_with(
        &mut self,
        mut hook: impl FnMut(&Observation, &mut Teacher, &mut World) -> Flow,
    ) -> Result<SessionResult, MjError> {
        self.log = Logger::new(self.params.log_rate_hz, self.cycle.dt());
        self.obs.reflex = None;
        for arm in &mut self.arms {
            arm.hand_force = Vector3::zeros();
        }
        let targets: Vec<_> = self
            .arms
            .iter()
            .map(|a| a.policy.as_ref().map(ArmPolicy::start_pose_world))
            .collect();
        if targets.iter().any(Option::is_some) {
            self.approach_to(&targets)?;
        }
        let dt = self.cycle.dt();
        let limit = self.time_limit();
        let period = 1.0 / self.params.rate_hz;
        // Arms without a policy hold where they are now.
        for i in 0..self.arms.len() {
            let s = &self.cycle.states()[i];
            *self.cycle.command_mut(i) = self.hold_command(i, s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        for arm in &mut self.arms {
            arm.restart();
        }
        self.shared_index = 0;
        let start_time = self.cycle.time();
        let mut t = 0.0;
        let mut next_update = 0.0;
        let mut step = 0usize;
        loop {
            // Policy and recording at the policy rate (sample k at t = k / rate).
            if t + 0.5 * dt >= next_update {
                self.policy_tick(t);
                next_update += period;
            }
            self.apply_hands(t);
            self.grippers.ramp(&mut self.cycle, dt);
            self.cycle.step()?;
            step += 1;
            t = step as f64 * dt;
            self.log_step(Phase::Execute);
            self.observe(t);
            self.add_effort(t, dt);
            let mut world = World::default();
            let flow = hook(&self.obs, &mut self.teacher, &mut world);
            if let Some((pos, yaw)) = world.place {
                self.place_object(pos, yaw)?;
                self.observe(t);
            }
            if world.restart {
                self.shared_index = 0;
            }
            for (i, a) in world.attractors.iter().enumerate() {
                if let (Some((pos, rot)), true) = (a, i < self.arms.len()) {
                    let free = self.arms[i].policy.is_none()
                        && self.cycle.command(i).mode != Mode::Teaching;
                    if free {
                        let q = self.cycle.q(i);
                        let c = self.cycle.command_mut(i);
                        c.goal_pos = *pos;
                        c.goal_rot = *rot;
                        // The posture spring follows the arm, as the studio's teleoperation:
                        // with both hands on an object the chain is closed, and a spring
                        // towards an old posture would push the hands off their attractors.
                        c.q_null = q;
                    }
                }
            }
            match flow {
                Flow::Stop => break,
                Flow::Continue if t < 10.0 * limit => {}
                _ => {
                    let script_over = t >= self.teacher.end();
                    if (script_over && self.all_finished()) || t >= limit {
                        break;
                    }
                }
            }
        }
        Ok(self.result(t, start_time))
    }

    /// The policy of arm i, if it has one.
    pub fn policy(&self, i: usize) -> Option<&ArmPolicy> {
        self.arms[i].policy.as_ref()
    }

    /// The world pose of arm i's base.
    pub fn base(&self, i: usize) -> Isometry3<f64> {
        self.arms[i].base
    }

    /// The pose of arm i in its base frame.
    pub fn base_pose(&self, i: usize) -> Isometry3<f64> {
        let s = &self.cycle.states()[i];
        self.arms[i].base.inverse() * Isometry3::from_parts(s.pos.into(), s.rot)
    }

    /// The scene: its data (objects), arm states and handles.
    pub fn plant(&self) -> &Plant<'m> {
        self.cycle.plant()
    }

    /// The scene, to move objects between steps (then call `Plant::refresh`).
    pub fn plant_mut(&mut self) -> &mut Plant<'m> {
        self.cycle.plant_mut()
    }

    /// The control cycle (commands and torques of the last step).
    pub fn cycle(&self) -> &Cycle<'m> {
        &self.cycle
    }
}
