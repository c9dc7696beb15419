//! Algorithm 1 of the paper in co-simulation: passive teaching, active teaching (correction)
//! and execution, for one or two arms, with the simulated teacher.
//!
//! Per arm, a pose + time-belief GGP runs at the recording rate (30 Hz) and sets the attractor,
//! its orientation and the gripper; the impedance controller runs at 1 kHz with the attractor
//! saturated and the stiffness regulated by σ (eq. 15). Two arms can be coupled (eq. 16–17)
//! with Δx_rel^des from their goals. Whatever the arms do is recorded at the recording rate in
//! each arm's base frame; in a correction that recording is the new demonstration, as in the
//! authors' system.

mod policy;

pub use policy::{ArmPolicy, PolicyOut};

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use crate::control::{
    ArmCommand, Controller, CouplingCommand, CouplingParams, ImpedanceParams, PAPER_STIFFNESS,
};
use crate::experiment::output::{fixed, CsvTable};
use crate::mujoco::{BodyId, MjError, Model};
use crate::policy::{ArmDemo, Demonstration, GgpParams, Recording};
use crate::robot::{Robot, Vector7};
use crate::scene::Side;
use crate::teacher::{Grasped, Teacher};

/// The authors' grasp threshold, m (reference: `franka_gripper` grasp below 0.07 m).
pub const GRASP_BELOW_M: f64 = 0.07;

/// What a [`Session::run_with`] hook asks for after a control step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// End as usual: when every policy has finished and the teacher's script is over, or at
    /// the time limit.
    Default,
    /// Keep running even if the usual end is reached (the hook ends the session itself; at
    /// most ten times the usual time limit).
    Continue,
    /// End now.
    Stop,
}

/// Parameters of a session.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SessionParams {
    /// Policy and recording rate, Hz (the authors' bimanual rate).
    pub rate_hz: f64,
    /// Rate of the logged time series, Hz.
    pub log_rate_hz: f64,
    pub ggp: GgpParams,
    pub impedance: ImpedanceParams,
    /// Nominal stiffness, N/m and Nm/rad (paper §V: 600 and 30).
    pub stiffness_linear: f64,
    pub stiffness_angular: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupling: Option<CouplingParams>,
    /// Before executing, the arms move to their demonstrations' start poses: within this
    /// distance, m, or for at most `approach_timeout_s`.
    pub approach_tolerance_m: f64,
    pub approach_timeout_s: f64,
    /// An execution ends when every arm's policy has reached its last node and its
    /// end-effector is within `finish_tolerance_m` of the end, or after
    /// `max_duration_factor` × the demonstration's duration + `extra_time_s`.
    pub finish_tolerance_m: f64,
    /// ... and within this angle of the end orientation, rad.
    pub finish_tolerance_rad: f64,
    pub max_duration_factor: f64,
    pub extra_time_s: f64,
    /// Binary grasp, as the authors' gripper interface: a recorded width below this, m, closes
    /// the gripper (it squeezes with its force limit), any other width opens it fully. None:
    /// the recorded width is the servo's set point.
    pub grasp_below_m: Option<f64>,
    /// A free body whose world position is logged beside the arms (e.g. "crate").
    pub object: Option<String>,
}

impl Default for SessionParams {
    fn default() -> SessionParams {
        SessionParams {
            rate_hz: 30.0,
            log_rate_hz: 50.0,
            ggp: GgpParams::default(),
            impedance: ImpedanceParams::default(),
            stiffness_linear: PAPER_STIFFNESS.0,
            stiffness_angular: PAPER_STIFFNESS.1,
            coupling: None,
            approach_tolerance_m: 0.005,
            approach_timeout_s: 8.0,
            finish_tolerance_m: 0.01,
            finish_tolerance_rad: 0.05,
            max_duration_factor: 2.0,
            extra_time_s: 5.0,
            grasp_below_m: Some(GRASP_BELOW_M),
            object: None,
        }
    }
}

/// What happened in a session.
#[derive(Debug, Clone)]
pub struct SessionResult {
    /// What the arms did during the execution phase, at the recording rate, base frames.
    pub recording: Recording,
    /// The time series (trajectory.csv).
    pub log: CsvTable,
    /// Per arm: did its policy finish (last node reached, within tolerance of the end)?
    pub finished: Vec<bool>,
    /// Per arm: the time belief at each policy update, with its session time (s, s).
    pub time_beliefs: Vec<Vec<(f64, f64)>>,
    /// Per arm: the smallest β (stiffness fraction, eq. 15) seen at each policy update.
    pub betas: Vec<Vec<(f64, f64)>>,
    /// Duration of the execution phase, s.
    pub duration: f64,
    /// Per arm: the end-effector's world position at each policy update, with its session
    /// time (s, m): the executed path, at the policy rate whatever the log rate.
    pub paths: Vec<Vec<(f64, Vector3<f64>)>>,
    /// Simulation time when the execution phase started (after the approach), s: the log's
    /// `t_s` minus this is session time.
    pub start_time: f64,
}

/// The columns of trajectory.csv, one row per arm and logged instant, all in the world frame:
/// time, the end-effector pose and the attractor, the mean principal stiffness in effect, σ,
/// β (eq. 15), the time belief, the norm of the external force (teacher plus contacts), the
/// gripper width and the phase; then, if the session follows an object, its position.
pub const TRAJECTORY_HEADER: [&str; 19] = [
    "t_s",
    "arm",
    "x_m",
    "y_m",
    "z_m",
    "qw",
    "qx",
    "qy",
    "qz",
    "goal_x_m",
    "goal_y_m",
    "goal_z_m",
    "k_lin_n_per_m",
    "sigma",
    "beta",
    "time_belief_s",
    "f_ext_n",
    "gripper_m",
    "phase",
];

/// The object columns appended to [`TRAJECTORY_HEADER`] when the session follows one.
pub const OBJECT_HEADER: [&str; 3] = ["object_x_m", "object_y_m", "object_z_m"];

/// One simulated scene with its arms, their policies and the teacher.
pub struct Session<'m> {
    pub robot: Robot<'m>,
    sides: Vec<Side>,
    bases: Vec<Isometry3<f64>>,
    policies: Vec<Option<ArmPolicy>>,
    pub teacher: Teacher,
    params: SessionParams,
    object: Option<BodyId>,
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let q = q.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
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
    ) -> Result<Session<'m>, crate::Error> {
        let controller = Controller::new(
            sides.len(),
            params.impedance,
            params
                .coupling
                .unwrap_or(CouplingParams::with_stiffness(0.0)),
            model.timestep(),
        );
        let robot = Robot::new(model, sides, controller)?;
        let bases: Vec<Isometry3<f64>> = robot
            .arms()
            .iter()
            .map(|a| {
                let p = robot.data.body_pos(a.base);
                let q = robot.data.body_quat(a.base);
                Isometry3::from_parts(
                    Vector3::from(p).into(),
                    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        q[0], q[1], q[2], q[3],
                    )),
                )
            })
            .collect();
        let policies = demos
            .into_iter()
            .zip(&bases)
            .map(|(d, base)| d.map(|d| ArmPolicy::new(d, *base, params.ggp)).transpose())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| crate::Error::Input(e.to_string()))?;
        let object = params
            .object
            .as_deref()
            .map(|name| model.body(name))
            .transpose()
            .map_err(|e| crate::Error::Input(e.to_string()))?;
        Ok(Session {
            robot,
            sides: sides.to_vec(),
            bases,
            policies,
            teacher,
            params,
            object,
        })
    }

    fn hold_command(&self, i: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) -> ArmCommand {
        ArmCommand {
            stiffness_linear: Matrix3::identity() * self.params.stiffness_linear,
            stiffness_angular: Matrix3::identity() * self.params.stiffness_angular,
            ..ArmCommand::hold(pos, rot, self.robot.states()[i].q)
        }
    }

    /// Moves every arm with a policy to its demonstration's start pose (phase "approach").
    fn approach(&mut self, log: &mut Logger) -> Result<(), MjError> {
        let targets: Vec<Option<(Vector3<f64>, UnitQuaternion<f64>)>> = self
            .policies
            .iter()
            .map(|p| p.as_ref().map(ArmPolicy::start_pose_world))
            .collect();
        self.approach_to(log, &targets)
    }

    /// Moves the arms to the given world poses (None: hold where it is) with the nominal
    /// stiffness, until every arm is within the approach tolerance and at rest, or at the
    /// approach timeout. Nothing is logged: use it to set a scene up before [`Session::run`].
    pub fn move_to(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        let mut log = Logger::new(
            &self.params,
            self.robot.data.model().timestep(),
            self.object.is_some(),
        );
        self.approach_to(&mut log, targets)
    }

    fn approach_to(
        &mut self,
        log: &mut Logger,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        let n = self.sides.len();
        let q_null: Vec<Vector7> = self.robot.states().iter().map(|s| s.q).collect();
        let mut commands: Vec<ArmCommand> = (0..n)
            .map(|i| {
                let s = &self.robot.states()[i];
                self.hold_command(i, s.pos, s.rot)
            })
            .collect();
        for (i, target) in targets.iter().enumerate().take(n) {
            if let Some((pos, rot)) = target {
                commands[i].goal_pos = *pos;
                commands[i].goal_rot = *rot;
                commands[i].q_null = q_null[i];
            }
        }
        let dt = self.robot.data.model().timestep();
        let steps = (self.params.approach_timeout_s / dt) as usize;
        let mut settled = 0usize;
        for _ in 0..steps {
            self.robot.step(&commands, None)?;
            log.maybe_log(self, &commands, "approach");
            let close = (0..n).all(|i| {
                let s = &self.robot.states()[i];
                (s.pos - commands[i].goal_pos).norm() < self.params.approach_tolerance_m
                    && s.rot.angle_to(&commands[i].goal_rot) < self.params.finish_tolerance_rad
                    && s.twist.norm() < 0.02
            });
            settled = if close { settled + 1 } else { 0 };
            if settled > (0.2 / dt) as usize {
                break;
            }
        }
        Ok(())
    }

    /// Runs the session: the approach (if any arm has a policy), then the execution with the
    /// teacher's script, until every policy has finished and the script is over.
    // The loops index several per-arm arrays (commands, states, recordings) by arm.
    #[allow(clippy::needless_range_loop)]
    pub fn run(&mut self) -> Result<SessionResult, MjError> {
        self.run_with(|_, _| Flow::Default)
    }

    /// [`Session::run`] with a hook called after every control step with the session time:
    /// it may watch the scene, move objects, add to the teacher's script, and decide when the
    /// session ends.
    #[allow(clippy::needless_range_loop)]
    pub fn run_with(
        &mut self,
        mut hook: impl FnMut(&mut Session<'m>, f64) -> Flow,
    ) -> Result<SessionResult, MjError> {
        let n = self.sides.len();
        let mut log = Logger::new(
            &self.params,
            self.robot.data.model().timestep(),
            self.object.is_some(),
        );
        if self.policies.iter().any(Option::is_some) {
            self.approach(&mut log)?;
        }
        let dt = self.robot.data.model().timestep();
        let demo_duration = self
            .policies
            .iter()
            .flatten()
            .map(|p| p.demo().duration())
            .fold(0.0, f64::max);
        let limit = (demo_duration * self.params.max_duration_factor + self.params.extra_time_s)
            .max(self.teacher.end());
        let period = 1.0 / self.params.rate_hz;
        // Hold poses for arms without a policy: where they are now.
        let holds: Vec<(Vector3<f64>, UnitQuaternion<f64>)> =
            self.robot.states().iter().map(|s| (s.pos, s.rot)).collect();
        let mut commands: Vec<ArmCommand> = (0..n)
            .map(|i| self.hold_command(i, holds[i].0, holds[i].1))
            .collect();
        let mut recorded: Vec<ArmDemo> = (0..n).map(|_| empty_arm_demo()).collect();
        let mut time_beliefs = vec![Vec::new(); n];
        let mut betas = vec![Vec::new(); n];
        let mut paths = vec![Vec::new(); n];
        let mut coupling = None;
        let mut t = 0.0;
        let mut next_update = 0.0;
        let mut step = 0usize;
        for p in self.policies.iter_mut().flatten() {
            p.reset();
        }
        let start_time = self.robot.data.time();
        loop {
            // Policy and recording at the policy rate (sample k at t = k / rate).
            if t + 0.5 * dt >= next_update {
                for i in 0..n {
                    let s = self.robot.states()[i].clone();
                    if self.teacher.demonstrating(i, t) {
                        commands[i] = ArmCommand::teaching(&s);
                    } else if let Some(p) = self.policies[i].as_mut() {
                        let out = p.update(&s.pos);
                        commands[i] = ArmCommand {
                            goal_pos: out.goal_world,
                            goal_rot: out.goal_rot_world,
                            beta: out.beta,
                            ..self.hold_command(i, s.pos, s.rot)
                        };
                        time_beliefs[i].push((t, out.time_belief));
                        betas[i].push((t, out.beta));
                        if let Some(g) = self.robot.arms()[i].gripper {
                            let width = match self.params.grasp_below_m {
                                Some(th) if out.gripper < th => 0.0,
                                Some(_) => crate::scene::panda::GRIPPER_MAX_OPENING,
                                None => out.gripper,
                            };
                            self.robot.data.ctrl_mut()[g.index()] = width;
                        }
                    } else if commands[i].mode == crate::control::Mode::Teaching {
                        // After a demonstration the arm stiffens where it was left.
                        commands[i] = self.hold_command(i, s.pos, s.rot);
                    }
                    // The teacher's button overrides the policy's gripper.
                    if let (Some(w), Some(g)) =
                        (self.teacher.gripper(i, t), self.robot.arms()[i].gripper)
                    {
                        self.robot.data.ctrl_mut()[g.index()] = w;
                    }
                    self.record(i, t, &mut recorded[i]);
                    paths[i].push((t, self.robot.states()[i].pos));
                }
                coupling = match (self.params.coupling, n) {
                    (Some(_), 2) => Some(CouplingCommand {
                        desired_rel: commands[1].goal_pos - commands[0].goal_pos,
                        beta: commands[0].beta.min(commands[1].beta),
                    }),
                    _ => None,
                };
                next_update += period;
            }
            // The teacher's hand.
            for i in 0..n {
                let s = &self.robot.states()[i];
                let grasped = Grasped {
                    pos: s.pos,
                    rot: s.rot,
                    vel: s.twist.fixed_rows::<3>(0).into_owned(),
                    omega: s.twist.fixed_rows::<3>(3).into_owned(),
                    goal: commands[i].goal_pos,
                };
                let (f, tau) = self.teacher.wrench(i, t, &grasped);
                self.robot.set_ee_wrench(i, f, tau);
                log.teacher_force[i] = f;
            }
            self.robot.step(&commands, coupling.as_ref())?;
            step += 1;
            t = step as f64 * dt;
            log.maybe_log(self, &commands, "execute");
            match hook(self, t) {
                Flow::Stop => break,
                Flow::Continue if t < 10.0 * limit => {}
                _ => {
                    let script_over = t >= self.teacher.end();
                    let done = (0..n).all(|i| self.finished(i));
                    if (script_over && done) || t >= limit {
                        break;
                    }
                }
            }
        }
        let finished = (0..n).map(|i| self.finished(i)).collect();
        let recording = Recording {
            arms: self.sides.iter().copied().zip(recorded).collect(),
        };
        Ok(SessionResult {
            recording,
            log: log.table,
            finished,
            time_beliefs,
            betas,
            paths,
            duration: t,
            start_time,
        })
    }

    /// An arm without a policy is always finished; one with a policy when it has reached its
    /// last node and is close to the end.
    pub fn finished(&self, i: usize) -> bool {
        match &self.policies[i] {
            None => true,
            Some(p) => {
                let (end, end_rot) = p.end_pose_world();
                let s = &self.robot.states()[i];
                p.at_end()
                    && (s.pos - end).norm() < self.params.finish_tolerance_m
                    && s.rot.angle_to(&end_rot) < self.params.finish_tolerance_rad
            }
        }
    }

    /// Appends arm i's pose (base frame) and gripper width at time t.
    fn record(&self, i: usize, t: f64, demo: &mut ArmDemo) {
        let s = &self.robot.states()[i];
        let local = self.bases[i].inverse() * Isometry3::from_parts(s.pos.into(), s.rot);
        demo.times.push(t);
        demo.positions.push(local.translation.vector.into());
        if let Some(o) = demo.orientations.as_mut() {
            // q and −q are the same rotation; keep the recording continuous (no sign flips
            // between samples), starting from the w ≥ 0 hemisphere.
            let mut q = quat_wxyz(&local.rotation);
            if let Some(prev) = o.last() {
                let dot: f64 = (0..4).map(|k| q[k] * prev[k]).sum();
                if dot < 0.0 {
                    q = q.map(|v| -v);
                }
            }
            o.push(q);
        }
        let width = self.robot.arms()[i]
            .gripper
            .map_or(0.0, |g| self.robot.data.actuator_length()[g.index()]);
        if let Some(g) = demo.gripper.as_mut() {
            g.push(width);
        }
    }

    /// The policy of arm i, if it has one.
    pub fn policy(&self, i: usize) -> Option<&ArmPolicy> {
        self.policies[i].as_ref()
    }

    /// The world pose of arm i's base.
    pub fn base(&self, i: usize) -> Isometry3<f64> {
        self.bases[i]
    }

    /// The pose of arm i in its base frame.
    pub fn base_pose(&self, i: usize) -> Isometry3<f64> {
        let s = &self.robot.states()[i];
        self.bases[i].inverse() * Isometry3::from_parts(s.pos.into(), s.rot)
    }
}

fn empty_arm_demo() -> ArmDemo {
    let mut d = Demonstration::new(Vec::new(), Vec::new());
    d.orientations = Some(Vec::new());
    d.gripper = Some(Vec::new());
    d
}

/// Writes the trajectory time series at the log rate.
struct Logger {
    table: CsvTable,
    every: usize,
    count: usize,
    teacher_force: Vec<Vector3<f64>>,
}

impl Logger {
    fn new(params: &SessionParams, dt: f64, object: bool) -> Logger {
        let mut header: Vec<&str> = TRAJECTORY_HEADER.to_vec();
        if object {
            header.extend(OBJECT_HEADER);
        }
        Logger {
            table: CsvTable::new(&header),
            every: ((1.0 / params.log_rate_hz) / dt).round().max(1.0) as usize,
            count: 0,
            teacher_force: vec![Vector3::zeros(); 2],
        }
    }

    /// Logs one row per arm every `every` steps. Decimals: time 1 ms, positions 0.1 mm,
    /// quaternions 1e-4, stiffness 0.1 N/m, σ and β 1e-3, forces 0.1 N.
    #[allow(clippy::needless_range_loop)]
    fn maybe_log(&mut self, session: &Session, commands: &[ArmCommand], phase: &str) {
        self.count += 1;
        if !self.count.is_multiple_of(self.every) {
            return;
        }
        let t = session.robot.data.time();
        let object = session.object.map(|b| session.robot.data.body_pos(b));
        for i in 0..session.sides.len() {
            let s = &session.robot.states()[i];
            let q = quat_wxyz(&s.rot);
            let goal = commands[i].goal_pos;
            let tq = &session.robot.torques()[i];
            let (sigma, beta, tb) = match session.policies[i].as_ref() {
                Some(p) if commands[i].mode != crate::control::Mode::Teaching => {
                    (p.last().sigma, p.last().beta, p.last().time_belief)
                }
                _ => (f64::NAN, f64::NAN, f64::NAN),
            };
            let f_ext = (session.robot.ee_contact_force(i)
                + self.teacher_force.get(i).copied().unwrap_or_default())
            .norm();
            let gripper = session.robot.arms()[i]
                .gripper
                .map(|g| session.robot.data.actuator_length()[g.index()]);
            let num = |v: f64, d: usize| {
                if v.is_nan() {
                    String::new()
                } else {
                    fixed(v, d)
                }
            };
            let mut row = vec![
                fixed(t, 3),
                session.sides[i].name().to_owned(),
                fixed(s.pos.x, 4),
                fixed(s.pos.y, 4),
                fixed(s.pos.z, 4),
                fixed(q[0], 4),
                fixed(q[1], 4),
                fixed(q[2], 4),
                fixed(q[3], 4),
                fixed(goal.x, 4),
                fixed(goal.y, 4),
                fixed(goal.z, 4),
                fixed(tq.law.stiffness_linear.trace() / 3.0, 1),
                num(sigma, 3),
                num(beta, 3),
                num(tb, 3),
                fixed(f_ext, 1),
                gripper.map_or(String::new(), |w| fixed(w, 4)),
                phase.to_owned(),
            ];
            if let Some(o) = object {
                row.extend(o.iter().map(|&v| fixed(v, 4)));
            }
            self.table.push(row);
        }
    }
}
