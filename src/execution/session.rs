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

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use super::arm::SessionArm;
use super::cycle::Cycle;
use super::log::{same_hemisphere, LogRow, Phase};
use super::logger::Logger;
use super::params::{Clock, Flow, SessionError, SessionParams, SessionResult};
use super::policy::ArmPolicy;
use super::replay::QposFrame;
use crate::control::{ArmCommand, Controller, CouplingCommand, CouplingParams, Mode};
use crate::mujoco::{BodyId, MjError, Model};
use crate::policy::{ArmDemo, Demonstration, Recording};
use crate::robot::{panda, quat_wxyz, Plant, Side};
use crate::teacher::{HandView, ObjectView, Observation, Reflex, Teacher};

/// The object a session follows: its body, its free joint's addresses and its half-sizes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Followed {
    pub(super) body: BodyId,
    /// qpos and qvel addresses of its free joint, if it has one.
    pub(super) free: Option<(usize, usize)>,
    pub(super) half: [f64; 3],
}

/// An attractor pose set from outside the session: position (world, m) and orientation.
type Attractor = (Vector3<f64>, UnitQuaternion<f64>);

/// What the experimenter does to the scene between control steps (from a session's hook):
/// put the followed object down somewhere; and what an input device commands (a teleoperator's
/// attractors). The teacher's hand acts through [`Teacher`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct World {
    place: Option<(Vector3<f64>, f64)>,
    /// Per arm (at most two): the attractor a teleoperation device sets for the next steps.
    attractors: [Option<Attractor>; 2],
    /// The person starts the shared clock's execution again ([`World::restart_execution`]).
    restart: bool,
}

impl World {
    /// Puts the followed object at `pos` (world, m), upright, turned by `yaw` rad about z, at
    /// rest, before the next step.
    pub fn place_object(&mut self, pos: Vector3<f64>, yaw: f64) {
        self.place = Some((pos, yaw));
    }

    /// Starts the execution again from its first sample, as a person does who runs the
    /// authors' `execute_dual` once more: with a shared clock ([`Clock::Shared`]) its index goes
    /// back to 0; each arm's own GGP re-localises its time belief from where the arm is, so for
    /// the per-arm clock this changes nothing.
    pub fn restart_execution(&mut self) {
        self.restart = true;
    }

    /// Sets arm `arm`'s attractor (world, m, and orientation) for the next steps, as a
    /// teleoperation device does: the arm holds it with the session's nominal stiffness, its
    /// nullspace posture where the arm is (an arm with a policy or in teaching mode ignores it).
    /// Arms beyond the second are ignored.
    pub fn set_attractor(&mut self, arm: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) {
        if let Some(a) = self.attractors.get_mut(arm) {
            *a = Some((pos, rot));
        }
    }
}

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
    /// Per arm: the gripper opening last commanded, m, towards which its set point moves at
    /// the gripper's speed.
    grip_target: Vec<Option<f64>>,
    /// The shared clock's time index ([`Clock::Shared`]).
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
        let body_arm = (0..model.nbody())
            .map(|b| {
                let name = model.name(crate::mujoco::ObjKind::Body, b).unwrap_or("");
                sides.iter().position(|s| name.starts_with(s.prefix()))
            })
            .collect();
        let log = Logger::new(params.log_rate_hz, model.timestep());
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
            grip_target: vec![None; sides.len()],
            shared_index: 0,
        };
        session.observe(0.0);
        Ok(session)
    }

    /// Turns on the robot's safety reflex as a person sees it ([`Observation::reflex`]): from
    /// the next run on, the first contact between two bodies of the arms (the two arms, or an
    /// arm with itself, where the scene generates such contacts) or a joint within
    /// `joint_margin_rad` of an end of its range (the Panda's published ranges,
    /// [`panda::JOINT_RANGE`]) is reported, and stays reported until the run ends. It only
    /// reads the simulation: the motion is the same with or without the watch.
    pub fn watch_safety(&mut self, joint_margin_rad: f64) {
        self.watch = Some(SafetyWatch { joint_margin_rad });
    }

    /// The reflex the watch sees now, if any.
    fn reflex_now(&self, watch: SafetyWatch) -> Option<Reflex> {
        let plant = self.cycle.plant();
        let model = plant.data.model();
        for c in plant.data.contacts() {
            let (g1, g2) = c.geoms();
            let (b1, b2) = (model.geom_body(g1), model.geom_body(g2));
            let arm = |b: BodyId| self.body_arm.get(b.index()).copied().flatten();
            // Neighbours in the chain touch at their joint (MuJoCo does not filter a link
            // against the base, which is welded to the world): not a collision.
            let adjacent = model.body_parent(b1) == b2 || model.body_parent(b2) == b1;
            if arm(b1).is_some() && arm(b2).is_some() && !adjacent {
                return Some(Reflex::SelfCollision);
            }
        }
        let m = watch.joint_margin_rad;
        let at_limit = plant.states().iter().any(|s| {
            s.q.iter()
                .zip(panda::JOINT_RANGE.iter())
                .any(|(q, [lo, hi])| *q < lo + m || *q > hi - m)
        });
        at_limit.then_some(Reflex::JointLimit)
    }

    /// Holding `pos`, `rot` with the session's nominal stiffness, nullspace at the arm's
    /// current posture.
    fn hold_command(&self, i: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) -> ArmCommand {
        ArmCommand {
            stiffness_linear: Matrix3::identity() * self.params.stiffness_linear,
            stiffness_angular: Matrix3::identity() * self.params.stiffness_angular,
            ..ArmCommand::hold(pos, rot, self.cycle.q(i))
        }
    }

    /// Moves the arms to the given world poses (None: hold where it is) with the nominal
    /// stiffness, until every arm is within the approach tolerance and at rest, or at the
    /// approach timeout. Nothing is logged: use it to set a scene up before [`Session::run`].
    pub fn move_to(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        let saved = std::mem::replace(
            &mut self.log,
            Logger::new(self.params.log_rate_hz, self.cycle.dt()),
        );
        let result = self.approach_to(targets);
        self.log = saved;
        result
    }

    /// Moves the arms to `targets` (phase "approach"), uncoupled.
    fn approach_to(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        let n = self.arms.len();
        for i in 0..n {
            let s = &self.cycle.states()[i];
            let mut command = self.hold_command(i, s.pos, s.rot);
            if let Some(Some((pos, rot))) = targets.get(i) {
                command.goal_pos = *pos;
                command.goal_rot = *rot;
            }
            *self.cycle.command_mut(i) = command;
        }
        self.cycle.set_coupling(None);
        let dt = self.cycle.dt();
        let steps = (self.params.approach_timeout_s / dt) as usize;
        let settle_steps = (0.2 / dt) as usize;
        let mut settled = 0usize;
        for _ in 0..steps {
            self.cycle.step()?;
            self.log_step(Phase::Approach);
            settled = if self.arms_at_their_goals() {
                settled + 1
            } else {
                0
            };
            if settled > settle_steps {
                break;
            }
        }
        Ok(())
    }

    /// Whether every arm is within the approach tolerance of its goal and at rest.
    fn arms_at_their_goals(&self) -> bool {
        (0..self.arms.len()).all(|i| {
            let s = &self.cycle.states()[i];
            let c = self.cycle.command(i);
            (s.pos - c.goal_pos).norm() < self.params.approach_tolerance_m
                && s.rot.angle_to(&c.goal_rot) < self.params.finish_tolerance_rad
                && s.twist.norm() < 0.02
        })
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
            self.ramp_grippers(dt);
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

    /// The longest execution: the demonstrations' duration times `max_duration_factor` plus
    /// `extra_time_s`, or the teacher's script if that is longer.
    fn time_limit(&self) -> f64 {
        let demo_duration = self
            .arms
            .iter()
            .filter_map(|a| a.policy.as_ref())
            .map(|p| p.demo().duration())
            .fold(0.0, f64::max);
        (demo_duration * self.params.max_duration_factor + self.params.extra_time_s)
            .max(self.teacher.end())
    }

    /// One policy step of every arm at session time `t`: taught arms go into teaching mode,
    /// arms with a policy follow it (attractor, β, gripper), the others hold; then the
    /// teacher's gripper button, the recording, and the coupling command from the goals.
    fn policy_tick(&mut self, t: f64) {
        let shared = self.shared_step(t);
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            if self.teacher.demonstrating(i, t) {
                *self.cycle.command_mut(i) = ArmCommand::teaching(&s);
            } else if let Some(p) = self.arms[i].policy.as_mut() {
                let out = match shared {
                    Some(k) => p.play(k, &s.pos),
                    None => p.update(&s.pos),
                };
                let hold = self.hold_command(i, s.pos, s.rot);
                *self.cycle.command_mut(i) = ArmCommand {
                    goal_pos: out.goal_world,
                    goal_rot: out.goal_rot_world,
                    beta: out.beta,
                    ..hold
                };
                let arm = &mut self.arms[i];
                arm.time_beliefs.push((t, out.time_belief));
                arm.betas.push((t, out.beta));
                self.set_gripper(i, self.gripper_width(out.gripper));
            } else if self.cycle.command(i).mode == Mode::Teaching {
                // After a demonstration the arm stiffens where it was left.
                *self.cycle.command_mut(i) = self.hold_command(i, s.pos, s.rot);
            }
            // The teacher's button overrides the policy's gripper.
            if let Some(w) = self.teacher.gripper(i, t) {
                self.set_gripper(i, w);
            }
            self.record(i, t);
        }
        let coupling = match (self.params.coupling, self.arms.len()) {
            (Some(_), 2) => {
                let (l, r) = (self.cycle.command(0), self.cycle.command(1));
                Some(CouplingCommand {
                    desired_rel: r.goal_pos - l.goal_pos,
                    beta: l.beta.min(r.beta),
                })
            }
            _ => None,
        };
        self.cycle.set_coupling(coupling);
    }

    /// The shared clock's index for this policy step, advanced first if every arm is within
    /// the clock's distance of its recorded pose at the current index (the authors'
    /// `continue_dual_traj`); None when the arms keep their own time (the per-arm clock, or
    /// an arm that is not run by a policy now).
    fn shared_step(&mut self, t: f64) -> Option<usize> {
        let Clock::Shared { within_m } = self.params.clock else {
            return None;
        };
        let run = (0..self.arms.len())
            .all(|i| self.arms[i].policy.is_some() && !self.teacher.demonstrating(i, t));
        if !run {
            return None;
        }
        let k = self.shared_index;
        let near = self.arms.iter().enumerate().all(|(i, a)| {
            let p = a.policy.as_ref().expect("checked above");
            (self.cycle.states()[i].pos - p.pose_at(k).0).norm() <= within_m
        });
        // The index names the pose the attractor is set to now; it moves on after it is sent
        // (the authors set the attractor, then `index += 1`).
        if near {
            self.shared_index = k + 1;
        }
        Some(if near { k } else { k.saturating_sub(1) })
    }

    /// Moves each gripper's set point towards its commanded opening by at most the gripper's
    /// speed over one control step (or at once without a speed bound).
    fn ramp_grippers(&mut self, dt: f64) {
        for i in 0..self.arms.len() {
            let (Some(g), Some(target)) = (self.cycle.arms()[i].gripper, self.grip_target[i])
            else {
                continue;
            };
            let ctrl = &mut self.cycle.plant_mut().data.ctrl_mut()[g.index()];
            *ctrl = match self.params.gripper_speed_m_per_s {
                Some(v) => {
                    let step = v * dt;
                    *ctrl + (target - *ctrl).clamp(-step, step)
                }
                None => target,
            };
        }
    }

    /// The gripper opening commanded for a recorded width (binary as the authors' interface,
    /// or the width itself).
    fn gripper_width(&self, recorded: f64) -> f64 {
        match self.params.grasp_below_m {
            Some(th) if recorded < th => 0.0,
            Some(_) => panda::GRIPPER_MAX_OPENING,
            None => recorded,
        }
    }

    /// Commands arm `i`'s gripper opening, m, if it has a gripper (reached at the gripper's
    /// speed, [`Session::ramp_grippers`]). With a bounded speed, a new command moves the
    /// fingers from where they are, as the Franka Hand's move and grasp actions do (not from
    /// the last set point, which a grasp leaves inside the object).
    fn set_gripper(&mut self, i: usize, width: f64) {
        let Some(g) = self.cycle.arms()[i].gripper else {
            return;
        };
        if self.params.gripper_speed_m_per_s.is_some() && self.grip_target[i] != Some(width) {
            let data = &mut self.cycle.plant_mut().data;
            let opening = data.actuator_length()[g.index()];
            data.ctrl_mut()[g.index()] = opening.clamp(0.0, panda::GRIPPER_MAX_OPENING);
        }
        self.grip_target[i] = Some(width);
    }

    /// The teacher's hand on every arm for the next step, from what the person sees.
    fn apply_hands(&mut self, t: f64) {
        self.observe(t);
        for i in 0..self.arms.len() {
            let (f, tau) = self.teacher.wrench(i, &self.obs);
            self.cycle.set_ee_wrench(i, f, tau);
            self.arms[i].hand_force = f;
            self.arms[i].engaged = self.teacher.touching(i, t);
        }
    }

    /// Adds the last control step, ending at `t`, to each arm's hand effort: the force applied
    /// over it, and the velocity at its start (the state just sensed, which the force was
    /// computed from).
    fn add_effort(&mut self, t: f64, dt: f64) {
        for (arm, hand) in self.arms.iter_mut().zip(&self.obs.hands) {
            let (f, engaged) = (arm.hand_force, arm.engaged);
            arm.effort.add_step(&f, &hand.vel, engaged, (t, dt));
        }
    }

    /// Updates what the person sees at session time `t`: the hands, the object, the
    /// contacts between them, and the force the person's hand exerts on each arm.
    fn observe(&mut self, t: f64) {
        let plant = self.cycle.plant();
        self.obs.t_s = t;
        for (i, s) in plant.states().iter().enumerate() {
            self.obs.hands[i] = HandView {
                pos: s.pos,
                rot: s.rot,
                vel: s.twist.fixed_rows::<3>(0).into_owned(),
                omega: s.twist.fixed_rows::<3>(3).into_owned(),
            };
            self.obs.felt[i] = self.arms[i].hand_force;
            self.obs.touching[i] = false;
        }
        self.obs.object = self.object.map(|o| {
            let q = plant.data.body_quat(o.body);
            let v = plant.data.body_cvel(o.body);
            ObjectView {
                pos: Vector3::from(plant.data.body_pos(o.body)),
                rot: UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[0], q[1], q[2], q[3],
                )),
                // cvel is [rotation; translation] at the subtree's centre of mass.
                vel: Vector3::new(v[3], v[4], v[5]),
                half: o.half,
            }
        });
        if let Some(o) = self.object {
            let model = plant.data.model();
            for c in plant.data.contacts() {
                let (g1, g2) = c.geoms();
                let (b1, b2) = (model.geom_body(g1), model.geom_body(g2));
                let other = if b1 == o.body {
                    b2
                } else if b2 == o.body {
                    b1
                } else {
                    continue;
                };
                if let Some(Some(arm)) = self.body_arm.get(other.index()) {
                    self.obs.touching[*arm] = true;
                }
            }
        }
        if let (Some(w), None) = (self.watch, self.obs.reflex) {
            self.obs.reflex = self.reflex_now(w);
        }
    }

    /// What the person sees now.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// Puts the followed object at `pos` (world, m), upright, turned by `yaw` rad about z, at
    /// rest (the experimenter's hand), and refreshes the arm states.
    pub fn place_object(&mut self, pos: Vector3<f64>, yaw: f64) -> Result<(), MjError> {
        let Some(Followed {
            free: Some((qa, va)),
            ..
        }) = self.object
        else {
            return Ok(());
        };
        let plant = self.cycle.plant_mut();
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        let qpos = plant.data.qpos_mut();
        qpos[qa..qa + 3].copy_from_slice(pos.as_slice());
        qpos[qa + 3..qa + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        plant.data.qvel_mut()[va..va + 6].fill(0.0);
        plant.refresh()?;
        let t = self.obs.t_s;
        self.observe(t);
        Ok(())
    }

    /// Whether every arm has finished.
    fn all_finished(&self) -> bool {
        (0..self.arms.len()).all(|i| self.finished(i))
    }

    /// Gathers what the run recorded.
    fn result(&mut self, duration: f64, start_time: f64) -> SessionResult {
        let finished = (0..self.arms.len()).map(|i| self.finished(i)).collect();
        let mut recording = Recording { arms: Vec::new() };
        let (mut time_beliefs, mut betas, mut paths) = (Vec::new(), Vec::new(), Vec::new());
        let mut effort = Vec::new();
        for arm in &mut self.arms {
            effort.push(std::mem::take(&mut arm.effort));
            let recorded = std::mem::replace(&mut arm.recorded, Demonstration::new(vec![], vec![]));
            recording.arms.push((arm.side, recorded));
            time_beliefs.push(std::mem::take(&mut arm.time_beliefs));
            betas.push(std::mem::take(&mut arm.betas));
            paths.push(std::mem::take(&mut arm.path));
        }
        let safety = self.cycle.take_safety();
        SessionResult {
            recording,
            safety,
            log: std::mem::take(&mut self.log.rows),
            frames: std::mem::take(&mut self.log.frames),
            finished,
            time_beliefs,
            betas,
            duration,
            paths,
            start_time,
            effort,
        }
    }

    /// An arm without a policy is always finished; one with a policy when it has reached its
    /// last node and is close to the end.
    pub fn finished(&self, i: usize) -> bool {
        match &self.arms[i].policy {
            None => true,
            Some(p) => {
                let (end, end_rot) = p.end_pose_world();
                let s = &self.cycle.states()[i];
                p.at_end()
                    && (s.pos - end).norm() < self.params.finish_tolerance_m
                    && s.rot.angle_to(&end_rot) < self.params.finish_tolerance_rad
            }
        }
    }

    /// Appends arm i's pose (base frame), gripper width and world path at time t.
    fn record(&mut self, i: usize, t: f64) {
        let width = self.cycle.arms()[i].gripper.map_or(0.0, |g| {
            self.cycle.plant().data.actuator_length()[g.index()]
        });
        self.arms[i].record(t, &self.cycle.states()[i], width);
    }

    /// Logs one row per arm every log period.
    fn log_step(&mut self, phase: Phase) {
        if !self.log.due() {
            return;
        }
        let t = self.cycle.time();
        let plant = self.cycle.plant();
        let object = self.object.map(|o| plant.data.body_pos(o.body));
        for (i, arm) in self.arms.iter().enumerate() {
            let s = &plant.states()[i];
            let command = self.cycle.command(i);
            let policy = arm
                .policy
                .as_ref()
                .filter(|_| command.mode != Mode::Teaching)
                .map(ArmPolicy::last);
            let gripper = plant.arms()[i]
                .gripper
                .map(|g| plant.data.actuator_length()[g.index()]);
            let quat = self.log.continuous(i, quat_wxyz(&s.rot));
            let row = LogRow {
                t_s: t,
                arm: arm.side,
                pos: s.pos.into(),
                quat,
                goal: command.goal_pos.into(),
                goal_quat: Some(same_hemisphere(quat_wxyz(&command.goal_rot), &quat)),
                goal_gripper_m: plant.arms()[i]
                    .gripper
                    .map(|g| plant.data.ctrl()[g.index()]),
                k_lin_n_per_m: self.cycle.torques()[i].law.stiffness_linear.trace() / 3.0,
                sigma: policy.map(|p| p.sigma),
                beta: policy.map(|p| p.beta),
                time_belief_s: policy.map(|p| p.time_belief),
                f_ext_n: (plant.ee_contact_force(i) + arm.hand_force).norm(),
                gripper_m: gripper,
                phase,
                object,
            };
            self.log.rows.push(row.quantized());
        }
        let frame = QposFrame {
            t_s: t,
            qpos: plant.data.qpos().to_vec(),
        };
        self.log.frames.push(frame.quantized());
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

/// The object named `name` in `model`: its body, its free joint and its box's half-sizes.
pub(super) fn follow(model: &Model, name: &str) -> Result<Followed, SessionError> {
    let missing = || SessionError::NoObject {
        name: name.to_owned(),
    };
    let body = model.body(name).map_err(|_| missing())?;
    let free = model
        .names(crate::mujoco::ObjKind::Joint)
        .into_iter()
        .filter_map(|(_, n)| model.joint(n).ok())
        .find(|&j| {
            model.joint_body(j) == body && model.joint_type(j) == crate::mujoco::JointType::Free
        })
        .map(|j| (model.joint_qpos_adr(j), model.joint_dof_adr(j)));
    let half = model
        .geom(&format!("{name}_geom"))
        .map(|g| model.geom_size(g))
        .unwrap_or([0.0; 3]);
    Ok(Followed { body, free, half })
}
