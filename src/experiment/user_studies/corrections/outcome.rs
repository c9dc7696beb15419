//! What the study records: each teacher's abilities, the two methods, each method's outcome and
//! each (teacher, task) pair's.

use super::config::CorrConfig;
use crate::execution::HandEffort;
use crate::rng::Rng;
use crate::teacher::HandParams;

/// One teacher's abilities.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Abilities {
    /// The force limit of their hand, N.
    pub force_max_n: f64,
    /// Their speed factor.
    pub speed_factor: f64,
    /// Their grip stiffness, N/m.
    pub grip_stiffness_n_per_m: f64,
    /// The force past which they slow down, N (their person's; None: the ideal observer,
    /// who keeps their pace). Fragments from before it read as None.
    #[serde(default)]
    pub comfort_force_n: Option<f64>,
}

impl Abilities {
    /// Teacher `k`'s abilities, from their own stream of the seed.
    pub fn draw(config: &CorrConfig, k: usize) -> Abilities {
        let mut rng = Rng::for_unit(config.protocol.seed, "user_corrections/teacher", k as u64);
        let t = &config.teachers;
        let force_max_n = rng.uniform_in(t.force_max_n[0], t.force_max_n[1]);
        let speed_factor = rng.uniform_in(t.speed_factor[0], t.speed_factor[1]);
        let grip_stiffness_n_per_m =
            rng.uniform_in(t.grip_stiffness_n_per_m[0], t.grip_stiffness_n_per_m[1]);
        Abilities {
            force_max_n,
            speed_factor,
            grip_stiffness_n_per_m,
            comfort_force_n: None,
        }
    }

    /// Their hand, from the study's base hand.
    pub fn hand(&self, base: &HandParams) -> HandParams {
        HandParams {
            force_max: self.force_max_n,
            stiffness: self.grip_stiffness_n_per_m,
            speed: base.speed * self.speed_factor,
            ..*base
        }
    }
}

/// How the teacher teaches the new start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// Correcting executions of the policy.
    Correct,
    /// Demonstrating the whole task again.
    Redemonstrate,
}

impl Method {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Correct => "correct",
            Method::Redemonstrate => "redemonstrate",
        }
    }
}

/// What one method gave in one pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodOutcome {
    /// The method.
    pub method: Method,
    /// Correction rounds, or new demonstrations.
    pub rounds: usize,
    /// Whether the cap was reached with the policy still failing (or the teacher had no
    /// correction for what failed).
    pub capped: bool,
    /// The behaviours used, `;` between rounds.
    pub behaviours: String,
    /// The teacher's hands over all rounds: engaged time, work, peak force, touched path.
    pub effort: HandEffort,
    /// The person's time on the task over all rounds: per round, from their first touch to
    /// the task's end (the last moment a plate moved), s.
    #[serde(default)]
    pub span_s: f64,
    /// Whether the teacher's last check execution succeeded (the teaching ended on a success).
    pub accepted: bool,
    /// What failed in that check.
    pub last_failures: String,
    /// The executions of the final policy, the teacher's last check first: success, final
    /// error (m).
    pub executions: Vec<(bool, f64)>,
}

/// One (teacher, task) pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairOutcome {
    /// The teacher.
    pub teacher: usize,
    /// The task's waypoints.
    pub waypoints: usize,
    /// The safety peaks of every session of the pair, per arm (safety.csv).
    #[serde(default)]
    pub safety: Vec<crate::experiment::safety::SafetyRow>,
    /// The teacher's abilities.
    pub abilities: Abilities,
    /// The first demonstration's effort.
    pub demo_effort: HandEffort,
    /// Whether the original policy succeeded at the new start (the negative control).
    pub control_success: bool,
    /// Its final error, m.
    pub control_error_m: f64,
    /// What failed in it.
    pub control_failures: String,
    /// Correcting, then re-demonstrating.
    pub methods: Vec<MethodOutcome>,
}

/// The paper's numbers (§V-E): 29 of 36 choices were to correct (11, 8, 10 of 12 with 0, 1, 2
/// waypoints); Likert Q4 ("corrections are LESS physically tiring") 1.67 ± 1.19 of 5.
pub const PAPER: &str = "29 of 36 (teacher, task) choices were to correct (11, 8 and 10 of 12 \
     with 0, 1 and 2 waypoints); corrections felt more physically demanding (Likert Q4 \"less \
     physically tiring\": 1.67 ± 1.19 of 5); shorter, smaller-handed or less muscular users \
     struggled more with corrections (observed, not measured)";
