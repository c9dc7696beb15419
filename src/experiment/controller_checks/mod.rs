//! The controller checks (the bounds of paper §IV-C to §IV-E): short MuJoCo runs of the
//! dual-Panda scene that measure the speed and force bounds of the safety saturation (eq. 9,
//! 14), teaching mode, stiffness regulation (eq. 15), dual-arm coupling (eq. 16–17), and the
//! joint torque and rate limits counted over every control step of every check.

pub mod checks;
mod harness;

use std::path::Path;

pub use harness::CheckSample;

use super::config::ControllerConfig;
use super::study::{Metric, Plan, ResultRow, RunRow, Study, StudyError, StudySummary};
use crate::control::{CouplingParams, ImpedanceParams};
use crate::io::csv;
use crate::mujoco::MjError;

/// Parameters of the checks.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckParams {
    /// The controller under test (the paper's defaults) and the coupling of the coupling
    /// check (eq. 16–17, K_c = 800 N/m).
    pub controller: ControllerConfig,
    /// Rate of the time-series CSVs, Hz (the controller runs at 1 kHz).
    pub log_rate_hz: f64,
    /// Distance of the step goal in the speed check, m.
    pub step_distance_m: f64,
    /// Rotation of the goal in the angular speed check, rad.
    pub step_rotation_rad: f64,
    /// How far behind the wall surface the goal is in the force check, m.
    pub wall_goal_depth_m: f64,
    /// External force of the teaching and σ = 1 checks, N.
    pub teach_force_n: f64,
    /// How long that force pushes, s.
    pub teach_push_s: f64,
    /// σ_th of eq. 15: σ at distance λ for the negative exponential kernel, 1 − e⁻¹.
    pub sigma_threshold: f64,
    /// Static force of the compliance checks, N.
    pub compliance_force_n: f64,
    /// Per-arm stiffness while the coupling check holds the arms, N/m. The follower moves by
    /// K_c / (K_arm + K_c) of the push; with the paper's K_arm = 600 N/m it would cover 57 % of a
    /// 5 cm push (2.1 cm relative error), so the check holds the arms softly, as SIMPLe does when
    /// a perturbation drives σ up.
    pub coupling_arm_stiffness_n_per_m: f64,
    /// How far the coupling check drags the left arm, m.
    pub coupling_push_m: f64,
}

impl CheckParams {
    /// The per-arm law under test.
    pub fn impedance(&self) -> ImpedanceParams {
        self.controller.impedance()
    }

    /// The coupling of the coupling check.
    pub fn coupling(&self) -> CouplingParams {
        self.controller.coupling_params()
    }
}

impl Default for CheckParams {
    fn default() -> CheckParams {
        CheckParams {
            controller: ControllerConfig::default(),
            log_rate_hz: 100.0,
            step_distance_m: 0.4,
            step_rotation_rad: 1.0,
            wall_goal_depth_m: 0.3,
            teach_force_n: 10.0,
            teach_push_s: 0.3,
            sigma_threshold: 1.0 - (-1f64).exp(),
            compliance_force_n: 12.0,
            coupling_arm_stiffness_n_per_m: 100.0,
            coupling_push_m: 0.05,
        }
    }
}

/// Which side of its bound a check's measurement must be on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// measured ≤ bound (an upper bound).
    AtMost,
    /// measured ≥ bound (a lower bound).
    AtLeast,
}

impl BoundKind {
    /// The CSV cell.
    pub fn name(self) -> &'static str {
        match self {
            BoundKind::AtMost => "at_most",
            BoundKind::AtLeast => "at_least",
        }
    }

    /// Whether `measured` is on the right side of `bound`.
    pub fn holds(self, measured: f64, bound: f64) -> bool {
        match self {
            BoundKind::AtMost => measured <= bound,
            BoundKind::AtLeast => measured >= bound,
        }
    }
}

/// One line of summary.csv: a measured quantity, its bound and which side of it passes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckRow {
    /// The check's name.
    pub name: String,
    /// What was measured, in `unit`.
    pub measured: f64,
    /// The bound, in `unit`.
    pub bound: f64,
    /// Upper or lower bound.
    pub kind: BoundKind,
    /// The unit of `measured` and `bound`.
    pub unit: String,
    /// Whether the measurement is within the bound.
    pub pass: bool,
}

impl CheckRow {
    fn new(name: &str, measured: f64, kind: BoundKind, bound: f64, unit: &str) -> CheckRow {
        CheckRow {
            name: name.to_owned(),
            measured,
            bound,
            kind,
            unit: unit.to_owned(),
            pass: kind.holds(measured, bound),
        }
    }

    /// measured ≤ bound.
    fn at_most(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
        CheckRow::new(name, measured, BoundKind::AtMost, bound, unit)
    }

    /// measured ≥ bound.
    fn at_least(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
        CheckRow::new(name, measured, BoundKind::AtLeast, bound, unit)
    }
}

crate::csv_record!(CheckRow as r {
    "name" => &r.name,
    "measured" => r.measured,
    "bound_kind" => r.kind.name(),
    "bound" => r.bound,
    "unit" => &r.unit,
    "pass" => r.pass,
});

/// One check: its time series and its summary rows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckRun {
    /// The check's name (its CSV file's stem).
    pub name: String,
    /// Both arms at the log rate.
    pub series: Vec<CheckSample>,
    /// Its rows of summary.csv.
    pub rows: Vec<CheckRow>,
    /// Control steps (per arm) at which a torque or torque-rate limit was exceeded.
    pub torque_violations: usize,
    /// See `torque_violations`.
    pub rate_violations: usize,
    /// Control steps run.
    pub steps: usize,
    /// Per arm, the safety peaks over every cycle of the check (safety.csv).
    #[serde(default)]
    pub safety: Vec<crate::experiment::safety::SafetyRow>,
}

impl CheckRun {
    fn new(name: &str, counted: harness::Counted, rows: Vec<CheckRow>) -> CheckRun {
        CheckRun {
            name: name.to_owned(),
            series: counted.series,
            rows,
            torque_violations: counted.torque_violations,
            rate_violations: counted.rate_violations,
            steps: counted.steps,
            safety: crate::experiment::safety::rows(None, name, &counted.safety),
        }
    }
}

/// A check run by one unit of work.
type CheckFn = fn(&CheckParams) -> Result<Vec<CheckRun>, MjError>;

/// The checks as independent units of work, in summary order.
pub const CHECKS: [(&str, CheckFn); 5] = [
    ("speed", checks::speed),
    ("force", |p| checks::force(p).map(|r| vec![r])),
    ("teach", |p| checks::teach(p).map(|r| vec![r])),
    ("regulation", checks::regulation),
    ("coupling", checks::coupling),
];

/// The summary rows of some runs, with the limit rows counted over all of them.
pub fn rows_of(runs: &[CheckRun]) -> Vec<CheckRow> {
    let mut rows: Vec<CheckRow> = runs.iter().flat_map(|r| r.rows.clone()).collect();
    let torque: usize = runs.iter().map(|r| r.torque_violations).sum();
    let rate: usize = runs.iter().map(|r| r.rate_violations).sum();
    rows.push(CheckRow::at_most(
        "limit_torque_violations",
        torque as f64,
        0.0,
        "steps",
    ));
    rows.push(CheckRow::at_most(
        "limit_torque_rate_violations",
        rate as f64,
        0.0,
        "steps",
    ));
    rows
}

/// Every check, in summary order.
pub fn run_all(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let mut runs = Vec::new();
    for (_, check) in CHECKS {
        runs.extend(check(params)?);
    }
    Ok(runs)
}

/// Writes `<name>.csv` per check, `summary.csv` and `manifest.json`; returns the summary rows.
pub fn write_runs(
    out: &Path,
    params: &CheckParams,
    runs: &[CheckRun],
) -> Result<Vec<CheckRow>, StudyError> {
    let rows = rows_of(runs);
    for run in runs {
        csv::write(&out.join(format!("{}.csv", run.name)), &run.series)?;
    }
    csv::write(&out.join("summary.csv"), &rows)?;
    crate::io::write_manifest(out, "controller_checks", params)?;
    Ok(rows)
}

/// The study: one unit per entry of [`CHECKS`].
pub struct ControllerChecks;

impl Study for ControllerChecks {
    type Config = CheckParams;
    type Context = ();
    type Fragment = Vec<CheckRun>;

    fn name(&self) -> &'static str {
        "controller_checks"
    }

    fn config(&self, _plan: &Plan) -> CheckParams {
        CheckParams::default()
    }

    fn units(&self, _config: &CheckParams) -> Vec<String> {
        CHECKS.iter().map(|(name, _)| (*name).to_owned()).collect()
    }

    fn unit_cost(&self) -> u32 {
        100
    }

    fn prepare(&self, _config: &CheckParams) -> Result<(), StudyError> {
        Ok(())
    }

    fn run_unit(
        &self,
        _context: &(),
        config: &CheckParams,
        index: usize,
    ) -> Result<Vec<CheckRun>, StudyError> {
        Ok((CHECKS[index].1)(config)?)
    }

    fn finish(
        &self,
        config: &CheckParams,
        fragments: Vec<Vec<CheckRun>>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let runs: Vec<CheckRun> = fragments.into_iter().flatten().collect();
        let rows = write_runs(dir, config, &runs)?;
        let safety: Vec<_> = runs.iter().flat_map(|r| r.safety.iter().cloned()).collect();
        crate::experiment::safety::write(dir, &safety)?;
        let passed = rows.iter().filter(|r| r.pass).count();
        Ok(StudySummary {
            rows: vec![ResultRow {
                what: "controller checks".to_owned(),
                ours: format!("{passed} of {} checks pass", rows.len()),
                paper: "(bounds of §IV-C to §IV-E)".to_owned(),
            }],
            figures: Vec::new(),
        })
    }

    fn runs(&self, _config: &CheckParams, fragments: &[Vec<CheckRun>]) -> Vec<RunRow> {
        let runs: Vec<CheckRun> = fragments.iter().flatten().cloned().collect();
        rows_of(&runs)
            .into_iter()
            .map(|r| RunRow {
                trial: None,
                item: None,
                label: r.name,
                metrics: vec![
                    ("measured", Metric::from(r.measured)),
                    ("pass", Metric::Flag(r.pass)),
                ],
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &["pass", "measured"]
    }

    /// The checks draw no random numbers.
    fn seed_key(&self) -> Option<&'static str> {
        None
    }
}
