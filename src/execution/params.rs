//! What a [`Session`](super::Session) is given and gives back: its parameters (rates, gains,
//! tolerances, the grasp threshold), what a hook may ask of it, its setup errors, and its
//! result (the recording, the typed log, the per-arm traces).

use nalgebra::Vector3;

use super::log::LogRow;
use crate::control::{CouplingParams, ImpedanceParams, PAPER_STIFFNESS};
use crate::policy::{GgpError, GgpParams, Recording};
use crate::robot::{RobotError, Side};

/// The authors' grasp threshold, m (their gripper interface grasps below 0.07 m).
pub const GRASP_BELOW_M: f64 = 0.07;

/// The Franka Hand's grasp speed the authors command, m/s (SIMPLe `panda.py` at bcd86cb:
/// `grip_command.goal.speed = 0.1`).
pub const GRIPPER_SPEED: f64 = 0.1;

/// How the arms' policies keep time in a two-arm execution.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Clock {
    /// Each arm its own GGP and time belief (Algorithm 1, paper §IV-B).
    PerArm,
    /// One time index for both arms, as the authors' `execute_dual` (SIMPLe `dual_panda.py`
    /// at bcd86cb, 147–300): each arm's attractor is its recorded pose at the index, which
    /// advances by one sample per policy step only while both arms are within `within_m` of
    /// their poses there (their `attractor_distance_threshold`, 0.08 m); the stiffness is not
    /// regulated (β = 1). An arm taught (in teaching mode) keeps its own GGP.
    Shared {
        /// Both arms within this of their recorded poses at the index, m.
        within_m: f64,
    },
}

/// What a [`Session::run_with`](super::Session::run_with) hook asks for after a control step.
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
    /// The GGP's kernel, length scales and time-cost cap.
    pub ggp: GgpParams,
    /// The impedance controller's gains and safety limits.
    pub impedance: ImpedanceParams,
    /// Nominal translational stiffness, N/m (paper §V: 600).
    pub stiffness_linear: f64,
    /// Nominal rotational stiffness, Nm/rad (paper §V: 30).
    pub stiffness_angular: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupling: Option<CouplingParams>,
    /// Before executing, the arms move to their demonstrations' start poses: within this
    /// distance, m, or for at most `approach_timeout_s`.
    pub approach_tolerance_m: f64,
    /// The longest approach, s.
    pub approach_timeout_s: f64,
    /// An execution ends when every arm's policy has reached its last node and its
    /// end-effector is within `finish_tolerance_m` of the end, or after
    /// `max_duration_factor` × the demonstration's duration + `extra_time_s`.
    pub finish_tolerance_m: f64,
    /// ... and within this angle of the end orientation, rad.
    pub finish_tolerance_rad: f64,
    /// See `finish_tolerance_m`.
    pub max_duration_factor: f64,
    /// See `finish_tolerance_m`, s.
    pub extra_time_s: f64,
    /// Binary grasp, as the authors' gripper interface: a recorded width below this, m, closes
    /// the gripper (it squeezes with its force limit), any other width opens it fully. None:
    /// the recorded width is the servo's set point.
    pub grasp_below_m: Option<f64>,
    /// A free body whose world position is logged beside the arms (e.g. "crate").
    pub object: Option<String>,
    /// How two arms with policies keep time.
    pub clock: Clock,
    /// The grippers' set point moves towards a commanded opening at most this fast, m/s
    /// (the Franka Hand closes at a bounded speed: [`GRIPPER_SPEED`], the authors' grasp
    /// speed); None: at once (the servo alone, which shuts 8 cm in under 0.1 s).
    pub gripper_speed_m_per_s: Option<f64>,
}

impl SessionParams {
    /// Holding `pos`, `rot` with the nominal stiffness, the nullspace at the arm's posture
    /// `q_null` now: what an arm does that no policy and no hand moves (the session, the
    /// stepper and the studio alike).
    pub fn hold_command(
        &self,
        q_null: crate::robot::Vector7,
        pos: Vector3<f64>,
        rot: nalgebra::UnitQuaternion<f64>,
    ) -> crate::control::ArmCommand {
        crate::control::ArmCommand {
            stiffness_linear: nalgebra::Matrix3::identity() * self.stiffness_linear,
            stiffness_angular: nalgebra::Matrix3::identity() * self.stiffness_angular,
            ..crate::control::ArmCommand::hold(pos, rot, q_null)
        }
    }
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
            clock: Clock::PerArm,
            gripper_speed_m_per_s: None,
        }
    }
}

/// Why a session could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The scene lacks part of an arm, or MuJoCo failed to make its data.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// A demonstration cannot make a policy.
    #[error("the {side} arm's demonstration cannot make a policy: {source}")]
    Policy {
        /// Which arm.
        side: Side,
        /// What is wrong with it.
        #[source]
        source: GgpError,
    },
    /// The object to follow is not in the scene.
    #[error("the scene has no body {name:?} to follow")]
    NoObject {
        /// The body name asked for.
        name: String,
    },
}

impl SessionError {
    /// The engine error inside, if MuJoCo is what failed.
    pub fn engine(&self) -> Option<&crate::mujoco::MjError> {
        match self {
            SessionError::Robot(RobotError::Engine(m)) => Some(m),
            _ => None,
        }
    }
}

/// What happened in a session.
#[derive(Debug, Clone)]
pub struct SessionResult {
    /// What the arms did during the execution phase, at the recording rate, base frames.
    pub recording: Recording,
    /// The time series (trajectory.csv), approach included.
    pub log: Vec<LogRow>,
    /// Per arm: the worst torque, torque step, speed and force of every control cycle of
    /// the session, approach included ([`super::safety`]).
    pub safety: Vec<(Side, super::safety::SafetyPeaks)>,
    /// The scene's full `qpos` at the instants of `log` (qpos.csv: what a replay needs).
    pub frames: Vec<super::replay::QposFrame>,
    /// Per arm: did its policy finish (last node reached, within tolerance of the end)?
    pub finished: Vec<bool>,
    /// Per arm: the time belief at each policy update, with its session time (s, s).
    pub time_beliefs: Vec<Vec<(f64, f64)>>,
    /// Per arm: β (stiffness fraction, eq. 15) at each policy update, with its session time.
    pub betas: Vec<Vec<(f64, f64)>>,
    /// Duration of the execution phase, s.
    pub duration: f64,
    /// Per arm: the end-effector's world position at each policy update, with its session
    /// time (s, m): the executed path, at the policy rate whatever the log rate.
    pub paths: Vec<Vec<(f64, Vector3<f64>)>>,
    /// Simulation time when the execution phase started (after the approach), s: the log's
    /// `t_s` minus this is session time.
    pub start_time: f64,
    /// Per arm: what the teacher's hand did on it during the execution phase.
    pub effort: Vec<HandEffort>,
}

/// What the teacher's hand did on one arm during a session's execution phase, integrated at
/// the control rate (every 1 ms step, with the force applied over the step and the
/// end-effector's velocity at its start, the state the force was computed from).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HandEffort {
    /// How long the hand held the arm (any action but the gripper button), s.
    pub engaged_s: f64,
    /// Mechanical work of the hand's force on the end-effector, ∫|F·v| dt, J (both signs
    /// count: braking an arm tires a person as pushing it does).
    pub work_j: f64,
    /// The largest force the hand applied, N.
    pub peak_force_n: f64,
    /// The force–time integral ∫|F| dt, N·s: what holding a force costs a person's muscles
    /// even where the arm does not move along it (and so no work is done).
    pub impulse_ns: f64,
    /// Length of the end-effector's path while the hand held it, m.
    pub path_m: f64,
    /// Session time at which the hand first held the arm, s (None: it never did).
    #[serde(default)]
    pub first_touch_s: Option<f64>,
    /// Session time at which it last let go (the end of its last held step), s.
    #[serde(default)]
    pub last_touch_s: Option<f64>,
}

impl HandEffort {
    /// Adds one control step of `dt` s ending at session time `t`: force `force` (N) applied
    /// while the end-effector moved at `vel` (m/s), `engaged` if the hand held the arm.
    pub fn add_step(
        &mut self,
        force: &Vector3<f64>,
        vel: &Vector3<f64>,
        engaged: bool,
        (t, dt): (f64, f64),
    ) {
        self.work_j += force.dot(vel).abs() * dt;
        self.peak_force_n = self.peak_force_n.max(force.norm());
        self.impulse_ns += force.norm() * dt;
        if engaged {
            self.engaged_s += dt;
            self.path_m += vel.norm() * dt;
            self.first_touch_s.get_or_insert(t - dt);
            self.last_touch_s = Some(t);
        }
    }

    /// The sum of two arms' (or two sessions') efforts: times, work and paths add, the peak is
    /// the larger, the first touch the earlier and the last the later (meaningful for the two
    /// arms of one session).
    pub fn plus(&self, other: &HandEffort) -> HandEffort {
        let pick = |a: Option<f64>, b: Option<f64>, f: fn(f64, f64) -> f64| match (a, b) {
            (Some(x), Some(y)) => Some(f(x, y)),
            (x, None) => x,
            (None, y) => y,
        };
        HandEffort {
            engaged_s: self.engaged_s + other.engaged_s,
            work_j: self.work_j + other.work_j,
            peak_force_n: self.peak_force_n.max(other.peak_force_n),
            impulse_ns: self.impulse_ns + other.impulse_ns,
            path_m: self.path_m + other.path_m,
            first_touch_s: pick(self.first_touch_s, other.first_touch_s, f64::min),
            last_touch_s: pick(self.last_touch_s, other.last_touch_s, f64::max),
        }
    }
}
