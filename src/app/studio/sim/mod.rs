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
//!
//! One job per file: this one holds the arms, the modes and what the studio reads of them;
//! `recorder` samples the arms for a recording, `modes` switches modes and runs executions
//! (with the correction that ends one), and `step` advances the simulation with the mouse's
//! springs and the teleoperation keys.

mod modes;
mod recorder;
mod step;

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};

use self::recorder::{Execution, Recorder};
use crate::control::{Controller, CouplingParams};
use crate::execution::{ArmPolicy, Cycle, SessionParams};
use crate::mujoco::render::Perturbation;
use crate::mujoco::{BodyId, Model};
use crate::policy::{ArmDemo, Recording};
use crate::robot::{panda, RobotError, Side};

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
}
