//! The `protocol` section: a study's sizes, seed, success criteria and logging.

use super::bounded;

/// The success radius around the reference object position, m (5 cm, our choice: the
/// paper reports the placements, not a radius): the default of `protocol.success_radius_m`.
pub const SUCCESS_RADIUS_M: f64 = 0.05;

/// The sizes, seed and logging of a study with trials.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// Trials, each with its own teaching and corrections (paper §V: 5; 1 to 1000).
    #[serde(deserialize_with = "bounded::count_from_one::<_, 1000>")]
    pub trials: usize,
    /// Executions of each trial's final policy (paper §V: 5; 1 to 1000).
    #[serde(deserialize_with = "bounded::count_from_one::<_, 1000>")]
    pub executions: usize,
    /// Seed: trial k draws its teacher and object poses from (seed, k).
    pub seed: u64,
    /// An execution succeeds when the object ends within this distance of the task's target,
    /// m (5 cm, our choice: the paper reports placements, not a radius).
    pub success_radius_m: f64,
    /// ... and tilted less than this from upright, degrees (10°, our choice).
    #[serde(default = "default_tilt")]
    pub success_tilt_deg: f64,
    /// ... and slipped less than this in the grasp, m (1 cm, our choice).
    #[serde(default = "default_slip")]
    pub slip_max_m: f64,
    /// Most correction rounds per trial; reaching it with the policy still failing is a
    /// failed trial (5, our choice; 0 runs the uncorrected policy: a negative control).
    #[serde(
        default = "default_rounds",
        deserialize_with = "bounded::count::<_, 100>"
    )]
    pub max_rounds: usize,
    /// Rate of the logged time series, Hz (the control loop runs at 1 kHz).
    pub log_rate_hz: f64,
    /// Whether each execution's time series is written (off in sweeps, to keep them small).
    pub time_series: bool,
    /// Whether every session of every trial (demonstrations, corrections, executions) is kept
    /// as a run folder, trial_K/runs/NAME/, for `simple render` and `simple export lerobot`
    /// (off: only trial 0's three runs of the video, to keep results/ small).
    #[serde(default)]
    pub keep_every_run: bool,
}

impl Default for Protocol {
    fn default() -> Protocol {
        Protocol {
            trials: 5,
            executions: 5,
            seed: 0,
            success_radius_m: SUCCESS_RADIUS_M,
            success_tilt_deg: default_tilt(),
            slip_max_m: default_slip(),
            max_rounds: default_rounds(),
            log_rate_hz: 50.0,
            time_series: true,
            keep_every_run: false,
        }
    }
}

fn default_tilt() -> f64 {
    10.0
}

fn default_slip() -> f64 {
    0.01
}

fn default_rounds() -> usize {
    5
}
