//! [`Episode`]: one seeded episode of a task: the scene from its "ready" keyframe, the object
//! put down from the seed, the arms brought to their start poses, then policy steps of 16 (or
//! 18, with each arm's stiffness factor) numbers, judged after every 1 ms control cycle as a
//! person judges a study's execution. The observations are Gymnasium's `agent_pos` (16) and
//! `environment_state` (7).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::TaskSpec;
use crate::execution::{ArmAction, SessionError, StepError, Stepper};
use crate::mujoco::{MjError, Model};
use crate::robot::quat_wxyz;
use crate::teacher::{failure_names, TaskJudge, Verdict};

/// Numbers in an action: per arm (left, then right) the attractor's position (3, world frame,
/// m), its quaternion (w, x, y, z) and the gripper width (m).
pub const ACTION_LEN: usize = 16;
/// Numbers in `agent_pos`: per arm (left, then right) the tool pose the controller read at
/// the start of the last control cycle (position 3, quaternion w, x, y, z 4) and the
/// measured gripper width (1, 0 for a plate).
pub const AGENT_POS_LEN: usize = 16;
/// Numbers in `environment_state`: the followed object's position (3) and quaternion (4).
pub const ENV_STATE_LEN: usize = 7;

/// Why an episode could not start.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    /// The scene lacks an arm or the object.
    #[error(transparent)]
    Setup(#[from] SessionError),
    /// MuJoCo failed while the arms approached their start.
    #[error(transparent)]
    Engine(#[from] MjError),
}

/// What a step reports besides the observation.
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// Episode time after the step, s.
    pub t_s: f64,
    /// Steps taken in this episode.
    pub steps: usize,
    /// Whether the episode has reached `env.max_steps`.
    pub truncated: bool,
    /// Whether a person would call the run a success if it ended now.
    pub is_success: bool,
    /// What they would say failed (`+` between failures; empty for none).
    pub failures: String,
    /// The object's distance from the target, m.
    pub error_m: f64,
}

/// A pose as 7 numbers, its quaternion in the hemisphere of `prev` (q and −q are one
/// rotation: a learned policy should not see the sign jump when w crosses 0, as it does for a
/// hand pointing down); the first one with w ≥ 0.
fn continuous(pos: [f64; 3], q: [f64; 4], prev: &mut Option<[f64; 4]>) -> [f64; 7] {
    let mut q = q;
    if let Some(p) = prev {
        if (0..4).map(|k| q[k] * p[k]).sum::<f64>() < 0.0 {
            q = q.map(|v| -v);
        }
    }
    *prev = Some(q);
    [pos[0], pos[1], pos[2], q[0], q[1], q[2], q[3]]
}

/// One episode of a task.
pub struct Episode<'m> {
    stepper: Stepper<'m>,
    judge: TaskJudge,
    steps: usize,
    max_steps: usize,
    settled: bool,
    /// The last observation, and the quaternions it holds (arms, object) for continuity.
    agent_pos: [f64; AGENT_POS_LEN],
    env_state: [f64; ENV_STATE_LEN],
    prev_quat: [Option<[f64; 4]>; 3],
}

impl<'m> Episode<'m> {
    /// An episode of `spec` in `model` (its compiled scene): the object put down at its
    /// nominal place plus a uniform offset within ± `spec.jitter_m` from `seed`, then the arms
    /// brought to `start` (left, right; None: the task's home poses).
    pub fn new(
        spec: &TaskSpec,
        model: &'m Model,
        seed: u64,
        start: Option<[(Vector3<f64>, UnitQuaternion<f64>); 2]>,
    ) -> Result<Episode<'m>, EpisodeError> {
        let mut stepper = Stepper::new(model, spec.params.clone())?;
        stepper.place_object(spec.object_start(model, seed)?, 0.0)?;
        let start = match start {
            Some(s) => s,
            None => spec.home(model)?,
        };
        let settled = stepper.approach(&start.map(Some))?;
        let criteria = spec.criteria(model)?;
        let mut e = Episode {
            stepper,
            judge: TaskJudge::new(criteria, 2),
            steps: 0,
            max_steps: spec.env.max_steps,
            settled,
            agent_pos: [0.0; AGENT_POS_LEN],
            env_state: [0.0; ENV_STATE_LEN],
            prev_quat: [None; 3],
        };
        e.refresh();
        Ok(e)
    }

    /// Whether the arms reached their start poses within the approach timeout.
    pub fn settled(&self) -> bool {
        self.settled
    }

    /// The actions of both arms from `ACTION_LEN` numbers, or `ACTION_LEN + 2` with each
    /// arm's stiffness factor β ∈ [0, 1] last (left, right); all checked.
    pub fn parse_action(action: &[f64]) -> Result<[ArmAction; 2], crate::execution::ActionError> {
        let bad = |m: String| crate::execution::ActionError(m);
        let beta = match action.len() {
            ACTION_LEN => [1.0, 1.0],
            n if n == ACTION_LEN + 2 => [action[ACTION_LEN], action[ACTION_LEN + 1]],
            n => {
                return Err(bad(format!(
                    "an action has {ACTION_LEN} numbers (or {} with the stiffness factors), \
                     not {n}",
                    ACTION_LEN + 2
                )))
            }
        };
        if let Some(v) = action.iter().find(|v| !v.is_finite()) {
            return Err(bad(format!("the action holds {v}, not a finite number")));
        }
        Ok([
            ArmAction::from_slice(&action[..8], beta[0])?,
            ArmAction::from_slice(&action[8..16], beta[1])?,
        ])
    }

    /// One policy step with `action` (see [`Episode::parse_action`]). A refused action
    /// changes nothing. After a MuJoCo error the episode cannot go on: start a new one.
    pub fn step(&mut self, action: &[f64]) -> Result<StepInfo, StepError> {
        let actions = Self::parse_action(action)?;
        self.step_actions(&actions)
    }

    /// One policy step with checked actions.
    pub fn step_actions(&mut self, actions: &[ArmAction; 2]) -> Result<StepInfo, StepError> {
        let judge = &mut self.judge;
        self.stepper.step(actions, |obs| judge.observe(obs))?;
        self.steps += 1;
        self.refresh();
        Ok(self.info())
    }

    fn refresh(&mut self) {
        let states = self.stepper.cycle().states();
        for (i, s) in states.iter().enumerate().take(2) {
            let pose = continuous(s.pos.into(), quat_wxyz(&s.rot), &mut self.prev_quat[i]);
            self.agent_pos[8 * i..8 * i + 7].copy_from_slice(&pose);
            self.agent_pos[8 * i + 7] = self.stepper.gripper_measured(i);
        }
        if let Some((p, q)) = self.stepper.object_pose() {
            self.env_state = continuous(p, q, &mut self.prev_quat[2]);
        }
    }

    /// What a step reports now.
    pub fn info(&self) -> StepInfo {
        let v = self.verdict();
        StepInfo {
            t_s: self.stepper.episode_time(),
            steps: self.steps,
            truncated: self.steps >= self.max_steps,
            is_success: v.success(),
            failures: failure_names(&v.failures),
            error_m: v.error_m,
        }
    }

    /// `agent_pos` now: per arm the tool pose and gripper width (see [`AGENT_POS_LEN`]).
    pub fn agent_pos(&self) -> &[f64; AGENT_POS_LEN] {
        &self.agent_pos
    }

    /// `environment_state` now: the object's pose.
    pub fn environment_state(&self) -> &[f64; ENV_STATE_LEN] {
        &self.env_state
    }

    /// The person's judgement if the run ended now.
    pub fn verdict(&self) -> Verdict {
        if self.steps == 0 {
            // Before the first step the judge has seen nothing (as in a session, whose judge
            // watches from the first cycle on): judge what a person sees at the start.
            let mut judge = self.judge.clone();
            judge.observe(self.stepper.observation());
            return judge.verdict();
        }
        self.judge.verdict()
    }

    /// The arms' base frames (left, right): where a demonstration's poses are expressed.
    pub fn bases(&self) -> [Isometry3<f64>; 2] {
        [self.stepper.base(0), self.stepper.base(1)]
    }

    /// The stepper (simulation, states, time).
    pub fn stepper(&self) -> &Stepper<'m> {
        &self.stepper
    }
}
