//! What a check gives: its time series and its rows of `summary.csv` (a measured quantity
//! against its bound), with the torque-limit rows counted over every check.

use super::harness::{CheckSample, Counted};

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
    pub(super) fn new(
        name: &str,
        measured: f64,
        kind: BoundKind,
        bound: f64,
        unit: &str,
    ) -> CheckRow {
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
    pub(super) fn at_most(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
        CheckRow::new(name, measured, BoundKind::AtMost, bound, unit)
    }

    /// measured ≥ bound.
    pub(super) fn at_least(name: &str, measured: f64, bound: f64, unit: &str) -> CheckRow {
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
    pub(super) fn new(name: &str, counted: Counted, rows: Vec<CheckRow>) -> CheckRun {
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
