//! `safety.csv`: the safety peaks of every run a study made, one row per run and arm, from the
//! [`SafetyPeaks`] measured at every 1 kHz control cycle; and the check of a results folder
//! against what the paper and the Panda bound ([`check()`](fn@check), `simple check-safety`).

mod check;

pub use check::{
    check, ClampWarning, SafetyCheck, SafetyError, Worst, CHECKS, FORCE_FACTOR, SPEED_FACTOR,
};

use std::path::Path;

use crate::execution::{SafetyPeaks, SessionResult};
use crate::io::csv::Fixed;
use crate::io::IoError;
use crate::robot::Side;

/// One run's peaks on one arm.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SafetyRow {
    /// The trial (or unit) it belongs to, if the study has trials.
    pub trial: Option<usize>,
    /// Which run (teaching, uncorrected, correction_1, execution_0, a check's name…).
    pub run: String,
    /// The arm.
    pub arm: Side,
    /// Its peaks.
    pub peaks: SafetyPeaks,
    /// The steady contact force of a static press, N, for the runs that measure one (the
    /// controller checks' `force_wall`): bounded by 1.1 F_max, the paper's static force.
    pub static_contact_force_n: Option<f64>,
}

/// The rows of a run's arms.
pub fn rows(trial: Option<usize>, run: &str, peaks: &[(Side, SafetyPeaks)]) -> Vec<SafetyRow> {
    peaks
        .iter()
        .map(|(arm, peaks)| SafetyRow {
            trial,
            run: run.to_owned(),
            arm: *arm,
            peaks: *peaks,
            static_contact_force_n: None,
        })
        .collect()
}

/// The rows of a session's arms.
pub fn session_rows(trial: Option<usize>, run: &str, result: &SessionResult) -> Vec<SafetyRow> {
    rows(trial, run, &result.safety)
}

crate::csv_record!(SafetyRow as r {
    "trial" => r.trial,
    "run" => r.run.as_str(),
    "arm" => r.arm.name(),
    "cycles" => r.peaks.cycles,
    "pushed_cycles" => r.peaks.pushed_cycles,
    "saturation" => r.peaks.saturation.name(),
    "spring_force_max_n" => Fixed(r.peaks.spring_force_n, 6),
    "spring_force_max_t_s" => Fixed(r.peaks.spring_force_t_s, 3),
    "spring_force_axis_max_n" => Fixed(r.peaks.spring_force_axis_n, 6),
    "f_max_n" => Fixed(r.peaks.f_max_n, 6),
    "spring_torque_max_nm" => Fixed(r.peaks.spring_torque_nm, 6),
    "spring_torque_axis_max_nm" => Fixed(r.peaks.spring_torque_axis_nm, 6),
    "tau_max_nm" => Fixed(r.peaks.tau_max_nm, 6),
    "coupling_spring_max_n" => Fixed(r.peaks.coupling_spring_n, 6),
    "coupling_f_max_n" => Fixed(r.peaks.coupling_f_max_n, 6),
    "ee_speed_max_m_per_s" => Fixed(r.peaks.ee_speed_m_per_s, 6),
    "ee_speed_max_t_s" => Fixed(r.peaks.ee_speed_t_s, 3),
    "v_max_m_per_s" => Fixed(r.peaks.v_max_m_per_s, 6),
    "static_contact_force_n" => r.static_contact_force_n.map(|f| Fixed(f, 6)),
    "damping_force_max_n" => Fixed(r.peaks.damping_force_n, 6),
    "total_force_max_n" => Fixed(r.peaks.total_force_n, 6),
    "total_force_max_t_s" => Fixed(r.peaks.total_force_t_s, 3),
    "total_force_damping_n" => Fixed(r.peaks.total_force_damping_n, 6),
    "torque_ratio_max" => Fixed(r.peaks.torque_ratio, 6),
    "torque_demand_ratio_max" => Fixed(r.peaks.torque_demand_ratio, 6),
    "torque_clamp_cycles" => r.peaks.torque_clamp_cycles,
    "torque_rate_max_nm_per_ms" => Fixed(r.peaks.torque_rate_nm_per_ms(), 6),
    "torque_demand_rate_max_nm_per_ms" => Fixed(r.peaks.torque_demand_rate_nm_per_ms(), 6),
    "rate_clamp_cycles" => r.peaks.rate_clamp_cycles,
    "dt_s" => Fixed(r.peaks.dt_s, 6),
});

/// Writes `dir/safety.csv`.
pub fn write(dir: &Path, rows: &[SafetyRow]) -> Result<(), IoError> {
    crate::io::csv::write(&dir.join("safety.csv"), rows)
}
