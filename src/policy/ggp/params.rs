//! The GGP's parameters (its state, kernel, length scales, time belief and uncertainty
//! settings, with the authors' code and the paper's text as named presets) and its errors.

use crate::policy::kernel::Kernel;

/// What the GGP's state is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StateKind {
    /// Pose only: a reactive "feedback" policy.
    #[serde(rename = "pose_only")]
    Pose,
    /// Time only: a "feed-forward" policy.
    #[serde(rename = "time_only")]
    Time,
    /// Pose and time belief, with the product kernel (SIMPLe's choice).
    #[serde(rename = "pose_time")]
    PoseTime,
}

impl std::str::FromStr for StateKind {
    type Err = crate::policy::kernel::UnknownChoice;
    fn from_str(s: &str) -> Result<StateKind, Self::Err> {
        match s {
            "pose" | "pose_only" => Ok(StateKind::Pose),
            "time" | "time_only" => Ok(StateKind::Time),
            "pose_time" | "pose+time" => Ok(StateKind::PoseTime),
            other => Err(crate::policy::kernel::UnknownChoice {
                what: "state",
                name: other.to_owned(),
                expected: "pose_only, time_only or pose_time",
            }),
        }
    }
}

/// How the time belief moves after a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeliefUpdate {
    /// The paper's rule (§III-D): t_b ← the time of the selected goal, however far that is.
    #[default]
    GoalTime,
    /// The authors' code (SIMPLe `panda.py` at bcd86cb, `GGP()`): the time kernel is centred
    /// `lookahead` samples after the belief μ; while σ is below its threshold μ moves by at
    /// most one sample per policy step towards the most correlated node, above it μ jumps
    /// there; the attractor is the node `lookahead` samples after the new μ. A held arm's
    /// belief then advances by at most a sample per step and only as far as pose and time
    /// agree.
    OneSample,
}

impl std::str::FromStr for BeliefUpdate {
    type Err = crate::policy::kernel::UnknownChoice;
    fn from_str(s: &str) -> Result<BeliefUpdate, Self::Err> {
        match s {
            "goal_time" => Ok(BeliefUpdate::GoalTime),
            "one_sample" => Ok(BeliefUpdate::OneSample),
            other => Err(crate::policy::kernel::UnknownChoice {
                what: "belief update",
                name: other.to_owned(),
                expected: "goal_time or one_sample",
            }),
        }
    }
}

/// GGP hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GgpParams {
    /// What the state is made of: pose + time for SIMPLe (paper §V).
    pub state: StateKind,
    /// Kernel on position: the negative exponential (paper §V).
    pub kernel_pose: Kernel,
    /// Kernel on time: the negative exponential (paper §V).
    pub kernel_time: Kernel,
    /// λ_x, in the demonstration's length unit (m on the robot): 0.05 (paper; authors' code).
    pub lambda_pose: f64,
    /// λ_t, s: 0.05 (paper).
    pub lambda_time: f64,
    /// Cap on the time part of the cost −ln k_t, i.e. a floor e^{−cap} on the time kernel:
    /// a node far from the time belief is penalised by at most this much, so a pose match
    /// can still win there. Without it (`None`, the plain product kernel) the time term
    /// dominates whenever the demonstration moves slower than λ_x / λ_t (1 m/s by default):
    /// the time belief then keeps running ahead of an arm that is held still. The authors'
    /// code clips the time term at 1 (their SIMPLe `ggp.py`); we use 2 (k_t ≥ e⁻²): with 1,
    /// an arm that lags 5 cm behind its goal can already match an earlier pass of the path
    /// and loop (seen in coupled execution of the dual recording); with 3 or more a held arm's
    /// belief runs ahead as without a cap (tests/execution.rs).
    pub time_cost_cap: Option<f64>,
    /// σ_th of eq. 15; None: σ at distance λ for the kernel (1 − e⁻¹ for the negative
    /// exponential, paper §III; the authors' code uses 1 − e⁻²).
    #[serde(default)]
    pub sigma_threshold: Option<f64>,
    /// Goal look-ahead, nodes: the label (the attractor) of node i is node i + this, capped at
    /// the last. 1 is the paper's next sample (§III); the authors' code looks 3 ahead.
    #[serde(default = "default_lookahead")]
    pub lookahead: usize,
    /// How the time belief moves (the paper's jump to the goal's time, or the authors' one
    /// sample per step).
    #[serde(default)]
    pub belief_update: BeliefUpdate,
}

fn default_lookahead() -> usize {
    1
}

impl GgpParams {
    /// The GGP as the authors' code ran the paper's robot experiments (SIMPLe at bcd86cb,
    /// "final experiments done for the last round of review", `panda.py` `GGP()`): the time
    /// term −|i − c|/λ_i clipped at 1, σ_th = 1 − e⁻², the belief moving one sample per step
    /// ([`BeliefUpdate::OneSample`]) and the attractor 3 samples ahead. With the clip at 1 a
    /// node within λ_x of the hand always has k ≥ e⁻², so an arm held on its own path keeps
    /// β = 1 and an attractor that runs ahead of it until the pose term stops the belief:
    /// a steady pull along the path, which the paper's person feels and overcomes. This is
    /// also how the paper's "σ(λ)" reads once the time term is clipped at 1: the uncertainty
    /// when the closest node is at distance λ_x with the time term at its clip,
    /// 1 − e^{−(1 + 1)}.
    pub fn authors_code() -> GgpParams {
        GgpParams {
            time_cost_cap: Some(1.0),
            sigma_threshold: Some(1.0 - (-2f64).exp()),
            lookahead: 3,
            belief_update: BeliefUpdate::OneSample,
            ..GgpParams::default()
        }
    }

    /// The GGP as the paper's text reads (§III, §V): σ_th = σ(λ) = 1 − e⁻¹ (the pose kernel
    /// alone at distance λ_x), the goal the next sample, t_b ← the goal's time. The text
    /// gives no clip of the time term; this keeps the project's cap of 2 (without one a held
    /// arm's belief runs ahead, tests/execution.rs). These are [`GgpParams::default`]'s.
    pub fn paper_text() -> GgpParams {
        GgpParams {
            sigma_threshold: Some(Kernel::NegExp.sigma_threshold()),
            ..GgpParams::default()
        }
    }
}

impl Default for GgpParams {
    fn default() -> GgpParams {
        GgpParams {
            state: StateKind::PoseTime,
            kernel_pose: Kernel::NegExp,
            kernel_time: Kernel::NegExp,
            lambda_pose: 0.05,
            lambda_time: 0.05,
            time_cost_cap: Some(2.0),
            sigma_threshold: None,
            lookahead: 1,
            belief_update: BeliefUpdate::GoalTime,
        }
    }
}

/// Why a GGP could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GgpError {
    /// No positions were given.
    #[error("a GGP needs at least one node")]
    Empty,
    /// Positions and timestamps differ in number.
    #[error("{points} positions but {times} timestamps")]
    SizeMismatch {
        /// Number of positions.
        points: usize,
        /// Number of timestamps.
        times: usize,
    },
    /// A timestamp is NaN or infinite, or earlier than the one before it.
    #[error("timestamps must be finite and non-decreasing (sample {index})")]
    BadTime {
        /// The offending sample.
        index: usize,
    },
    /// A position has a NaN or infinite coordinate.
    #[error("position {index} is not finite")]
    BadPosition {
        /// The offending sample.
        index: usize,
    },
    /// A length scale is zero, negative or not finite.
    #[error(
        "length scales must be positive and finite (λ_x = {lambda_pose}, λ_t = {lambda_time})"
    )]
    BadLengthScale {
        /// λ_x as given.
        lambda_pose: f64,
        /// λ_t as given, s.
        lambda_time: f64,
    },
}
