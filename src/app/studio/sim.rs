//! The studio's simulation: both arms in the 1 kHz [`Cycle`], in one of four modes, and what
//! the person does to them.
//!
//! - **Teach**: every arm in teaching mode (K = D = 0, gravity compensation only, paper
//!   §III-A); the mouse's perturbation spring moves them (Algorithm 1a).
//! - **Teleop**: every arm holds its attractor with the nominal stiffness; the keyboard moves
//!   the selected arm's attractor at a set speed while a key is held (rate control,
//!   translation and rotation), the paper's teleoperation alternative.
//! - **Execute**: each arm with a demonstration approaches its start, then follows its
//!   pose + time-belief GGP at the recording rate (Algorithm 1c) with the stiffness regulated
//!   by σ (eq. 15) and optionally the coupling (eq. 16–17). Dragging an arm meanwhile is an
//!   interactive correction (Algorithm 1b): what the arms did during the run is recorded, and
//!   when the run ends it becomes the demonstration of every executing arm, as in the
//!   authors' system.
//! - **Hold**: every arm holds where it is (after an execution).
//!
//! Recording (toggled by the person) samples both arms at the recording rate (30 Hz) in
//! their base frames, in our demonstration format; a finished recording becomes the
//! demonstration of each arm that moved during it.

use nalgebra::{Isometry3, Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::control::{ArmCommand, Controller, CouplingCommand, CouplingParams, Mode as LawMode};
use crate::execution::{ArmPolicy, Cycle, SessionParams};
use crate::mujoco::render::Perturbation;
use crate::mujoco::{BodyId, MjError, Model};
use crate::policy::{ArmDemo, Demonstration, Recording};
use crate::robot::{panda, quat_wxyz, RobotError, Side};

/// What the arms do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Teaching mode: gravity compensation only.
    Teach,
    /// The keyboard moves the selected arm's attractor.
    Teleop,
    /// The learned policies run.
    Execute,
    /// Every arm holds where it is.
    Hold,
}

impl Mode {
    /// Its name on the overlay.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Teach => "teach (gravity compensation only)",
            Mode::Teleop => "teleoperation",
            Mode::Execute => "execute",
            Mode::Hold => "hold",
        }
    }
}

/// Translation speed of the teleoperated attractor while a key is held, m/s (well below the
/// paper's 0.61 m/s free-motion bound, eq. 9).
pub const TELEOP_SPEED_M_S: f64 = 0.10;
/// Rotation speed of the teleoperated attractor, rad/s.
pub const TELEOP_SPEED_RAD_S: f64 = 0.5;
/// A recording becomes the demonstration of the arms whose end-effector moved more than this
/// during it, m.
pub const TAUGHT_MIN_TRAVEL_M: f64 = 0.01;

/// The teleoperation keys held now: a velocity direction in the world frame (each component
/// −1, 0 or 1) for translation and for rotation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Teleop {
    /// Translation direction (x forward, y right, z up).
    pub translate: [f64; 3],
    /// Rotation axis direction.
    pub rotate: [f64; 3],
}

/// A recording in progress: both arms at the recording rate, base frames.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// Simulation time of the first sample (None: nothing recorded yet), s.
    start_s: Option<f64>,
    next_s: f64,
    period_s: f64,
    arms: Vec<(Side, ArmDemo)>,
}

impl Recorder {
    fn new(sides: &[Side], now: f64, rate_hz: f64) -> Recorder {
        let empty = || {
            let mut d = Demonstration::new(Vec::new(), Vec::new());
            d.orientations = Some(Vec::new());
            d.gripper = Some(Vec::new());
            d
        };
        Recorder {
            start_s: None,
            next_s: now,
            period_s: 1.0 / rate_hz,
            arms: sides.iter().map(|&s| (s, empty())).collect(),
        }
    }

    /// Samples recorded so far.
    pub fn len(&self) -> usize {
        self.arms.first().map_or(0, |(_, d)| d.len())
    }

    fn push(&mut self, i: usize, t: f64, local: &Isometry3<f64>, gripper: f64) {
        let start = *self.start_s.get_or_insert(t);
        let demo = &mut self.arms[i].1;
        // Sample times from 0 at the first sample, at the control step's 1 ms resolution.
        demo.times
            .push(crate::execution::log::at_resolution(t - start, 3));
        demo.positions.push(local.translation.vector.into());
        if let Some(o) = demo.orientations.as_mut() {
            // Keep the quaternions continuous (q and −q are one rotation).
            let mut q = quat_wxyz(&local.rotation);
            if let Some(prev) = o.last() {
                if (0..4).map(|k| q[k] * prev[k]).sum::<f64>() < 0.0 {
                    q = q.map(|v| -v);
                }
            }
            o.push(q);
        }
        if let Some(g) = demo.gripper.as_mut() {
            g.push(gripper);
        }
    }

    /// The recording, both arms.
    pub fn recording(&self) -> Recording {
        Recording {
            arms: self.arms.clone(),
        }
    }

    /// How far each arm's end-effector travelled from its first sample, at most, m.
    fn travel(&self) -> Vec<f64> {
        self.arms
            .iter()
            .map(|(_, d)| {
                let Some(first) = d.positions.first() else {
                    return 0.0;
                };
                d.positions
                    .iter()
                    .map(|p| {
                        (0..3)
                            .map(|k| (p[k] - first[k]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}

/// An execution in progress.
#[derive(Debug, Clone)]
struct Execution {
    /// Simulation time when the policies started (None: still approaching their starts).
    started_s: Option<f64>,
    /// When the approach began, s.
    approach_since_s: f64,
    /// Which arms were dragged while the policies ran (an interactive correction).
    dragged: Vec<bool>,
    /// What the arms did while the policies ran.
    recorder: Recorder,
}

/// One arm of the studio.
struct Arm {
    side: Side,
    base: Isometry3<f64>,
    /// The body the perturbation pulls when the hand is selected (the end-effector site's).
    hand: BodyId,
    demo: Option<ArmDemo>,
    policy: Option<ArmPolicy>,
    /// The attractor in teleoperation and hold.
    attractor: (Vector3<f64>, UnitQuaternion<f64>),
    /// The gripper command in teaching and teleoperation, m (open by default).
    gripper_m: f64,
    /// The perturbation's force on the hand at the last step, N.
    pull_n: Vector3<f64>,
}

/// What the overlay shows of one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmView {
    /// Which arm.
    pub side: Side,
    /// Mean principal translational stiffness in effect, N/m.
    pub k_lin_n_per_m: f64,
    /// σ of the policy, while executing.
    pub sigma: Option<f64>,
    /// The time belief, s, while executing.
    pub time_belief_s: Option<f64>,
    /// Gripper opening, m, if the arm has a gripper.
    pub gripper_m: Option<f64>,
    /// Norm of the external force on the end-effector (contacts and the mouse's spring), N.
    pub f_ext_n: f64,
    /// Whether it has a demonstration.
    pub has_demo: bool,
}

/// The studio's scene, arms and modes.
pub struct Sim<'m> {
    cycle: Cycle<'m>,
    arms: Vec<Arm>,
    mode: Mode,
    params: SessionParams,
    coupled: bool,
    recorder: Option<Recorder>,
    last_recording: Option<Recording>,
    execution: Option<Execution>,
    next_tick_s: f64,
    /// The mouse's perturbation (what is selected, and the spring while pulling).
    pub perturbation: Perturbation,
    /// The other hand while both hands are pulled together, and the offset of its reference
    /// from the first's.
    follower: Option<(Perturbation, Vector3<f64>)>,
    /// Messages for the person (newest last).
    messages: Vec<String>,
}

impl<'m> Sim<'m> {
    /// Both arms of `model` from keyframe "ready", in teaching mode, with `demos` (left,
    /// right) as their demonstrations.
    pub fn new(
        model: &'m Model,
        demos: [Option<ArmDemo>; 2],
        params: SessionParams,
        coupled: bool,
    ) -> Result<Sim<'m>, RobotError> {
        let controller = Controller::new(
            2,
            params.impedance,
            params
                .coupling
                .unwrap_or_else(|| CouplingParams::with_stiffness(0.0)),
            model.timestep(),
        );
        let cycle = Cycle::new(model, &Side::BOTH, controller)?;
        let mut arms = Vec::new();
        for (k, (side, demo)) in Side::BOTH.into_iter().zip(demos).enumerate() {
            let plant = cycle.plant();
            let handles = &plant.arms()[k];
            let p = plant.data.body_pos(handles.base);
            let q = plant.data.body_quat(handles.base);
            let base = Isometry3::from_parts(
                Vector3::from(p).into(),
                UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
            );
            let s = &plant.states()[k];
            arms.push(Arm {
                side,
                base,
                hand: model.site_body(handles.ee),
                demo,
                policy: None,
                attractor: (s.pos, s.rot),
                gripper_m: panda::GRIPPER_MAX_OPENING,
                pull_n: Vector3::zeros(),
            });
        }
        let mut sim = Sim {
            cycle,
            arms,
            mode: Mode::Teach,
            params,
            coupled,
            recorder: None,
            last_recording: None,
            execution: None,
            next_tick_s: 0.0,
            perturbation: Perturbation::new(),
            follower: None,
            messages: Vec::new(),
        };
        sim.set_mode(Mode::Teach);
        Ok(sim)
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.cycle.time()
    }

    /// The control period, s (1 ms: the paper's 1 kHz).
    pub fn dt(&self) -> f64 {
        self.cycle.dt()
    }

    /// The scene's data (for rendering).
    pub fn data(&self) -> &crate::mujoco::Data<'m> {
        &self.cycle.plant().data
    }

    /// Whether arm coupling is on for executions.
    pub fn coupled(&self) -> bool {
        self.coupled
    }

    /// Whether a recording is in progress, and its samples.
    pub fn recording_samples(&self) -> Option<usize> {
        self.recorder.as_ref().map(Recorder::len)
    }

    /// Takes the messages for the person.
    pub fn take_messages(&mut self) -> Vec<String> {
        std::mem::take(&mut self.messages)
    }

    fn say(&mut self, text: String) {
        self.messages.push(text);
    }

    /// The arm whose hand (or any other part) is `body`, if any: the arm's links carry its
    /// name prefix.
    pub fn arm_of(&self, body: BodyId) -> Option<usize> {
        let model = self.cycle.plant().data.model();
        let name = model.name(crate::mujoco::ObjKind::Body, body.index())?;
        self.arms
            .iter()
            .position(|a| name.starts_with(a.side.prefix()))
    }

    /// Arm `i`'s joint angles, rad.
    pub fn arm_q(&self, i: usize) -> [f64; 7] {
        self.cycle.q(i).into()
    }

    /// The body a drag of arm `i` pulls: its hand.
    pub fn hand(&self, i: usize) -> BodyId {
        self.arms[i].hand
    }

    /// Which arm is selected (its hand, or any of its links).
    pub fn selected_arm(&self) -> Option<usize> {
        self.perturbation.body().and_then(|b| self.arm_of(b))
    }

    /// Sets the demonstration of arm `i`.
    pub fn set_demo(&mut self, i: usize, demo: ArmDemo) {
        self.arms[i].demo = Some(demo);
        self.arms[i].policy = None;
    }

    /// Toggles the arms' coupling for executions.
    pub fn toggle_coupling(&mut self) {
        self.coupled = !self.coupled;
        let text = format!(
            "coupling (eq. 16-17) {} for executions",
            if self.coupled { "on" } else { "off" }
        );
        self.say(text);
    }

    /// Switches mode. Entering Execute builds each demonstrated arm's policy and starts the
    /// approach to its start pose; with no demonstration it stays in the current mode.
    pub fn set_mode(&mut self, mode: Mode) {
        if mode == Mode::Execute {
            self.start_execution();
            return;
        }
        if self.mode == Mode::Execute && self.execution.is_some() {
            self.finish_execution("stopped");
        }
        self.mode = mode;
        for i in 0..self.arms.len() {
            let s = &self.cycle.states()[i];
            self.arms[i].attractor = (s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        self.apply_mode_commands();
    }

    fn hold_command(&self, i: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) -> ArmCommand {
        ArmCommand {
            stiffness_linear: Matrix3::identity() * self.params.stiffness_linear,
            stiffness_angular: Matrix3::identity() * self.params.stiffness_angular,
            ..ArmCommand::hold(pos, rot, self.cycle.q(i))
        }
    }

    /// The commands of the teaching, teleoperation and hold modes.
    fn apply_mode_commands(&mut self) {
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let command = match self.mode {
                Mode::Teach => ArmCommand::teaching(&s),
                Mode::Teleop | Mode::Hold => {
                    let (p, r) = self.arms[i].attractor;
                    self.hold_command(i, p, r)
                }
                Mode::Execute => continue,
            };
            *self.cycle.command_mut(i) = command;
            let w = self.arms[i].gripper_m;
            self.set_gripper(i, w);
        }
    }

    fn start_execution(&mut self) {
        let mut any = false;
        for i in 0..self.arms.len() {
            let arm = &mut self.arms[i];
            arm.policy = None;
            if let Some(d) = arm.demo.clone() {
                match ArmPolicy::new(d, arm.base, self.params.ggp) {
                    Ok(p) => {
                        arm.policy = Some(p);
                        any = true;
                    }
                    Err(e) => {
                        let text =
                            format!("the {} demonstration cannot make a policy: {e}", arm.side);
                        self.say(text);
                    }
                }
            }
        }
        if !any {
            self.say(
                "nothing to execute: record a demonstration (R in teach mode), or drop a \
                 .csv/.npz demonstration on the window"
                    .to_owned(),
            );
            return;
        }
        let now = self.time();
        self.execution = Some(Execution {
            started_s: None,
            approach_since_s: now,
            dragged: vec![false; self.arms.len()],
            recorder: Recorder::new(&Side::BOTH, now, self.params.rate_hz),
        });
        self.mode = Mode::Execute;
        // Arms without a policy hold where they are; the others approach their starts.
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let (p, r) = self.arms[i]
                .policy
                .as_ref()
                .map_or((s.pos, s.rot), ArmPolicy::start_pose_world);
            self.arms[i].attractor = (s.pos, s.rot);
            *self.cycle.command_mut(i) = self.hold_command(i, p, r);
        }
        self.cycle.set_coupling(None);
        self.say("execute: approaching the demonstrations' start poses".to_owned());
    }

    /// Ends an execution: if an arm was dragged while the policies ran, the recording of the
    /// run becomes the demonstration of every executing arm (Algorithm 1b); then hold.
    fn finish_execution(&mut self, why: &str) {
        let Some(ex) = self.execution.take() else {
            return;
        };
        let ran = ex.started_s.map_or(0.0, |t0| self.time() - t0);
        let corrected: Vec<Side> = (0..self.arms.len())
            .filter(|&i| ex.dragged[i] && self.arms[i].policy.is_some())
            .map(|i| self.arms[i].side)
            .collect();
        let mut text = format!("execution {why} after {ran:.1} s");
        if !corrected.is_empty() && ex.recorder.len() >= 2 {
            let rec = ex.recorder.recording();
            let mut replaced = Vec::new();
            for i in 0..self.arms.len() {
                if self.arms[i].policy.is_some() {
                    if let Some(d) = rec.arm(self.arms[i].side) {
                        self.arms[i].demo = Some(d.clone());
                        replaced.push(self.arms[i].side.name());
                    }
                }
            }
            text.push_str(&format!(
                "; interactive correction of the {} arm: the run's recording ({} samples) is \
                 the new demonstration of {}",
                corrected
                    .iter()
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join(" and "),
                ex.recorder.len(),
                replaced.join(" and ")
            ));
            self.last_recording = Some(rec);
        }
        self.say(text);
        for arm in &mut self.arms {
            arm.policy = None;
        }
        self.mode = Mode::Hold;
        for i in 0..self.arms.len() {
            let s = &self.cycle.states()[i];
            self.arms[i].attractor = (s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        self.apply_mode_commands();
    }

    /// Starts or stops recording. A stopped recording is kept for saving and becomes the
    /// demonstration of each arm that moved during it.
    pub fn toggle_recording(&mut self) {
        match self.recorder.take() {
            None => {
                self.recorder = Some(Recorder::new(&Side::BOTH, self.time(), self.params.rate_hz));
                let text = format!("recording at {} Hz", self.params.rate_hz);
                self.say(text);
            }
            Some(rec) => {
                let n = rec.len();
                if n < 2 {
                    self.say(format!("recording stopped: only {n} samples, not kept"));
                    return;
                }
                let travel = rec.travel();
                let recording = rec.recording();
                let mut taught = Vec::new();
                for (i, t) in travel.iter().enumerate() {
                    if *t > TAUGHT_MIN_TRAVEL_M {
                        if let Some(d) = recording.arm(self.arms[i].side) {
                            self.set_demo(i, d.clone());
                            taught.push(self.arms[i].side.name());
                        }
                    }
                }
                let text = format!(
                    "recording stopped ({n} samples, {:.2} s); {}",
                    (n - 1) as f64 / self.params.rate_hz,
                    if taught.is_empty() {
                        "no arm moved more than 1 cm, no demonstration changed".to_owned()
                    } else {
                        format!("it is the demonstration of {}", taught.join(" and "))
                    }
                );
                self.say(text);
                self.last_recording = Some(recording);
            }
        }
    }

    /// The recording to save: the one in progress, or the last one.
    pub fn recording_to_save(&self) -> Option<Recording> {
        match &self.recorder {
            Some(r) if r.len() >= 2 => Some(r.recording()),
            _ => self.last_recording.clone(),
        }
    }

    /// Opens or closes the selected arm's gripper (teaching, teleoperation, hold).
    pub fn toggle_gripper(&mut self, i: usize) {
        let arm = &mut self.arms[i];
        arm.gripper_m = if arm.gripper_m > 0.5 * panda::GRIPPER_MAX_OPENING {
            0.0
        } else {
            panda::GRIPPER_MAX_OPENING
        };
        let w = arm.gripper_m;
        self.set_gripper(i, w);
    }

    fn set_gripper(&mut self, i: usize, width: f64) {
        if let Some(g) = self.cycle.arms()[i].gripper {
            self.cycle.plant_mut().data.ctrl_mut()[g.index()] = width;
        }
    }

    /// Starts pulling both hands: the selected one with `perturbation`, the other arm's hand
    /// following it at its current offset (the "both hands" mode).
    pub fn follow_with_other_hand(&mut self) -> Result<(), MjError> {
        self.follower = None;
        let Some(i) = self.selected_arm() else {
            return Ok(());
        };
        if !self.perturbation.is_active() {
            return Ok(());
        }
        let other = 1 - i;
        let mut p = Perturbation::new();
        p.grab(self.data(), self.arms[other].hand)?;
        let offset = Vector3::from(p.reference()) - Vector3::from(self.perturbation.reference());
        self.follower = Some((p, offset));
        Ok(())
    }

    /// Stops pulling (the selection stays).
    pub fn release(&mut self) {
        self.perturbation.stop();
        self.follower = None;
    }

    /// Advances the simulation by one control period with the teleoperation keys `teleop`
    /// (applied to the selected arm in teleoperation mode).
    pub fn step(&mut self, teleop: &Teleop) -> Result<(), MjError> {
        let dt = self.dt();
        if self.mode == Mode::Teleop {
            if let Some(i) = self.selected_arm() {
                let (p, r) = &mut self.arms[i].attractor;
                *p += Vector3::from(teleop.translate) * (TELEOP_SPEED_M_S * dt);
                let w = Vector3::from(teleop.rotate) * (TELEOP_SPEED_RAD_S * dt);
                if w.norm() > 0.0 {
                    *r = UnitQuaternion::from_scaled_axis(w) * *r;
                }
                let (p, r) = self.arms[i].attractor;
                let command = self.hold_command(i, p, r);
                *self.cycle.command_mut(i) = command;
            }
        }
        let t = self.time();
        if t + 0.5 * dt >= self.next_tick_s {
            self.tick(t)?;
            self.next_tick_s = t + 1.0 / self.params.rate_hz;
        }
        self.apply_pull()?;
        self.cycle.step()
    }

    /// The mouse's springs: MuJoCo computes them into `xfrc_applied`; the hands' entries are
    /// handed to the plant as end-effector wrenches (it writes those bodies' entries itself),
    /// with the torque that keeps the force acting at the centre of mass.
    fn apply_pull(&mut self) -> Result<(), MjError> {
        if let Some((f, offset)) = self.follower.as_mut() {
            let r = Vector3::from(self.perturbation.reference()) + *offset;
            f.set_reference(r.into());
        }
        let data = &mut self.cycle.plant_mut().data;
        data.xfrc_applied_mut().fill(0.0);
        self.perturbation.apply(data)?;
        if let Some((f, _)) = &self.follower {
            f.apply(data)?;
        }
        for i in 0..self.arms.len() {
            let hand = self.arms[i].hand;
            let data = &mut self.cycle.plant_mut().data;
            let b = 6 * hand.index();
            let x = data.xfrc_applied_mut();
            let f = Vector3::new(x[b], x[b + 1], x[b + 2]);
            let tau = Vector3::new(x[b + 3], x[b + 4], x[b + 5]);
            x[b..b + 6].fill(0.0);
            let com = Vector3::from(data.body_com(hand));
            let lever = self.cycle.states()[i].pos - com;
            self.cycle.set_ee_wrench(i, f, tau - lever.cross(&f));
            self.arms[i].pull_n = f;
            if f.norm() > 0.0 {
                if let Some(ex) = self.execution.as_mut() {
                    if ex.started_s.is_some() {
                        ex.dragged[i] = true;
                    }
                }
            }
        }
        Ok(())
    }

    /// One step at the recording rate: the modes' commands, the policies, the recordings.
    fn tick(&mut self, t: f64) -> Result<(), MjError> {
        match self.mode {
            Mode::Teach => self.apply_mode_commands(),
            Mode::Execute => self.execution_tick(t),
            Mode::Teleop | Mode::Hold => {}
        }
        let poses: Vec<(Isometry3<f64>, f64)> = (0..self.arms.len())
            .map(|i| {
                let s = &self.cycle.states()[i];
                let local =
                    self.arms[i].base.inverse() * Isometry3::from_parts(s.pos.into(), s.rot);
                let width = self.cycle.arms()[i].gripper.map_or(0.0, |g| {
                    self.cycle.plant().data.actuator_length()[g.index()]
                });
                (local, width)
            })
            .collect();
        for rec in [
            self.recorder.as_mut(),
            self.execution
                .as_mut()
                .filter(|e| e.started_s.is_some())
                .map(|e| &mut e.recorder),
        ]
        .into_iter()
        .flatten()
        {
            if t + 1e-9 >= rec.next_s {
                for (i, (local, width)) in poses.iter().enumerate() {
                    rec.push(i, t, local, *width);
                }
                rec.next_s += rec.period_s;
            }
        }
        Ok(())
    }

    fn execution_tick(&mut self, t: f64) {
        let Some(ex) = self.execution.as_ref() else {
            return;
        };
        if ex.started_s.is_none() {
            let at_start = (0..self.arms.len()).all(|i| {
                let s = &self.cycle.states()[i];
                let c = self.cycle.command(i);
                (s.pos - c.goal_pos).norm() < self.params.approach_tolerance_m
                    && s.twist.norm() < 0.02
            });
            if at_start || t - ex.approach_since_s > self.params.approach_timeout_s {
                for arm in &mut self.arms {
                    if let Some(p) = arm.policy.as_mut() {
                        p.reset();
                    }
                }
                if let Some(ex) = self.execution.as_mut() {
                    ex.started_s = Some(t);
                    ex.recorder = Recorder::new(&Side::BOTH, t, self.params.rate_hz);
                }
                self.say("execute: the policies run (drag an arm to correct it)".to_owned());
            } else {
                return;
            }
        }
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let hold = self.hold_command(i, s.pos, s.rot);
            let Some(p) = self.arms[i].policy.as_mut() else {
                continue;
            };
            let out = p.update(&s.pos);
            *self.cycle.command_mut(i) = ArmCommand {
                goal_pos: out.goal_world,
                goal_rot: out.goal_rot_world,
                beta: out.beta,
                ..hold
            };
            let width = match self.params.grasp_below_m {
                Some(th) if out.gripper < th => 0.0,
                Some(_) => panda::GRIPPER_MAX_OPENING,
                None => out.gripper,
            };
            self.set_gripper(i, width);
        }
        let coupling = match (self.coupled, &self.arms[..]) {
            (true, [l, r]) if l.policy.is_some() && r.policy.is_some() => {
                let (cl, cr) = (self.cycle.command(0), self.cycle.command(1));
                Some(CouplingCommand {
                    desired_rel: cr.goal_pos - cl.goal_pos,
                    beta: cl.beta.min(cr.beta),
                })
            }
            _ => None,
        };
        self.cycle.set_coupling(coupling);
        let done = (0..self.arms.len()).all(|i| self.finished(i));
        if done {
            self.finish_execution("finished");
        }
    }

    /// An arm without a policy is finished; one with a policy at its last node near the end.
    fn finished(&self, i: usize) -> bool {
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

    /// What the overlay shows of each arm.
    pub fn arm_views(&self) -> Vec<ArmView> {
        let plant = self.cycle.plant();
        (0..self.arms.len())
            .map(|i| {
                let arm = &self.arms[i];
                let command = self.cycle.command(i);
                let policy = arm
                    .policy
                    .as_ref()
                    .filter(|_| {
                        command.mode != LawMode::Teaching
                            && self
                                .execution
                                .as_ref()
                                .is_some_and(|e| e.started_s.is_some())
                    })
                    .map(ArmPolicy::last);
                ArmView {
                    side: arm.side,
                    k_lin_n_per_m: self.cycle.torques()[i].law.stiffness_linear.trace() / 3.0,
                    sigma: policy.map(|p| p.sigma),
                    time_belief_s: policy.map(|p| p.time_belief),
                    gripper_m: plant.arms()[i]
                        .gripper
                        .map(|g| plant.data.actuator_length()[g.index()]),
                    f_ext_n: (plant.ee_contact_force(i) + arm.pull_n).norm(),
                    has_demo: arm.demo.is_some(),
                }
            })
            .collect()
    }
}
