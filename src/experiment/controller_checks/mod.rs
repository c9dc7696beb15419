//! The controller checks (the bounds of paper §IV-C to §IV-E): short MuJoCo runs of the
//! dual-Panda scene that measure the speed and force bounds of the safety saturation (eq. 9,
//! 14), teaching mode, stiffness regulation (eq. 15), dual-arm coupling (eq. 16–17), and the
//! joint torque and rate limits counted over every control step of every check.

pub mod checks;
mod harness;
mod params;
mod run;

use std::path::Path;

pub use harness::CheckSample;
pub use params::CheckParams;
pub use run::{rows_of, BoundKind, CheckRow, CheckRun};

use super::study::{Metric, Plan, ResultRow, RunRow, Study, StudyError, StudySummary};
use crate::io::csv;
use crate::mujoco::MjError;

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
