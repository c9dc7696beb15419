//! What the study records: the two methods, each attempt, each method's outcome per participant.

use super::task::Cause;
use crate::teacher::person::Person;

/// The two teaching methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Two 6-D mice driving the attractors.
    Teleoperation,
    /// The hand drags both plates.
    Kinesthetic,
}

impl Method {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Teleoperation => "teleoperation",
            Method::Kinesthetic => "kinesthetic",
        }
    }
}

/// One attempt of a method, as recorded.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AttemptRecord {
    /// Its duration on the session's clock, s.
    pub duration_s: f64,
    /// What failed (None: success).
    pub failure: Option<Cause>,
    /// The person's aimed movements in it (first movements and corrections).
    pub movements: usize,
    /// The largest force of the person's hands on the plates, N (0 with the mice).
    pub peak_force_n: f64,
    /// The work of their hands, ∫|F·v| dt over both arms, J (0 with the mice).
    pub work_j: f64,
}

/// One method's teaching by one operator and its learned policy's executions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodOutcome {
    /// The method.
    pub method: Method,
    /// 1 if the operator used it first, 2 second.
    pub order: usize,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptRecord>,
    /// Per execution of the learned policy: success, and the error from the target, m.
    pub executions: Vec<(bool, f64, String)>,
}

impl MethodOutcome {
    /// Whether an attempt succeeded (the last one, then).
    pub fn taught(&self) -> bool {
        self.attempts.last().is_some_and(|a| a.failure.is_none())
    }

    /// The teaching time, s: every attempt's duration, restarts included (None: never taught).
    pub fn teaching_time_s(&self) -> Option<f64> {
        self.taught()
            .then(|| self.attempts.iter().map(|a| a.duration_s).sum())
    }

    /// Restarts: attempts after the first.
    pub fn restarts(&self) -> usize {
        self.attempts.len().saturating_sub(1)
    }

    /// The cause of the last failed attempt (None: none failed).
    pub fn last_failure(&self) -> Option<Cause> {
        self.attempts.iter().rev().find_map(|a| a.failure)
    }
}

/// One participant: who they are and both methods.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatorOutcome {
    /// The participant's index.
    pub operator: usize,
    /// The person, as drawn (their first attempt's traits).
    pub person: Person,
    /// Teleoperation, then kinesthetic teaching (whatever the order).
    pub methods: Vec<MethodOutcome>,
    /// The safety peaks of every session, per arm (safety.csv).
    #[serde(default)]
    pub safety: Vec<crate::experiment::safety::SafetyRow>,
}
