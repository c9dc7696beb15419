//! What a dual-arm study writes, typed until written: per trial, the demonstrations and
//! corrections (our recording CSV, each arm in its base frame, as the policies use them) and
//! one time series per execution (world frame); `trials.csv`, `executions.csv`, `summary.csv`
//! (ours beside the paper's), a figure in the style of the paper's Figs. 7–9, and
//! `manifest.json`.

use std::path::Path;

use super::outcome::{ExecutionRecord, TrialOutcome};
use crate::execution::log::series_csv;
use crate::execution::LogRow;
use crate::experiment::plot::{Figure, FigureError, Layer, Panel, Rgb, BLUE, RED};
use crate::experiment::safety::SafetyRow;
use crate::experiment::stats::mean_std;
use crate::io::{csv, write_atomic, IoError};
use crate::robot::Side;

/// One row of trials.csv: a trial's record and how its executions went.
struct TrialRow<'a>(&'a TrialOutcome);

crate::csv_record!(TrialRow<'_> as o {
    "trial" => o.0.trial.trial,
    "object_dx_m" => o.0.trial.object_dx_m,
    "object_dy_m" => o.0.trial.object_dy_m,
    "correction_rounds" => o.0.trial.correction_rounds,
    "round_triggers" => o.0.trial.round_triggers.as_str(),
    "round_kinds" => o.0.trial.round_kinds.as_str(),
    "round_failures" => o.0.trial.round_failures.as_str(),
    "capped" => o.0.trial.capped,
    "control_success" => o.0.trial.control_success,
    "control_error_m" => o.0.trial.control_error_m,
    "control_failures" => o.0.trial.control_failures.as_str(),
    "control_arrival_gap_s" => o.0.trial.control_arrival_gap_s,
    "arrival_gap_after_s" => o.0.trial.arrival_gap_after_s,
    "reference_x_m" => o.0.trial.reference[0],
    "reference_y_m" => o.0.trial.reference[1],
    "reference_z_m" => o.0.trial.reference[2],
    "reference_error_m" => o.0.trial.reference_error_m,
    "reference_tilt_deg" => o.0.trial.reference_tilt_deg,
    "demo_check_error_m" => o.0.trial.demo_check_error_m,
    "drag_beta_min" => o.0.trial.drag_beta_min,
    "drag_belief_jump_s" => o.0.trial.drag_belief_jump_s,
    "person_reaction_s" => o.0.person.map(|p| p.reaction_s),
    "person_look_s" => o.0.person.map(|p| p.look_s),
    "person_position_sd_m" => o.0.person.map(|p| p.position_sd_m),
    "person_relative_sd_m" => o.0.person.map(|p| p.relative_sd_m),
    "person_comfort_force_n" => o.0.person.and_then(|p| p.comfort_force_n),
    "hold_near_m" => o.0.hold_near_m,
    "press_near_m" => o.0.press_near_m,
    "hands_on_s" => o.0.person_time.hands_on_s,
    "person_time_s" => o.0.person_time.watched_s,
    "executions" => o.0.executions.len(),
    "successes" => o.0.executions.iter().filter(|e| e.success).count(),
    "successes_ref" => o.0.executions.iter().filter(|e| e.success_ref).count(),
});

/// One row of rounds.csv: how many trials needed this many correction rounds, ours and the
/// paper's.
struct RoundsRow {
    rounds: usize,
    trials: usize,
    capped: usize,
    paper: usize,
}

crate::csv_record!(RoundsRow as r {
    "correction_rounds" => r.rounds,
    "trials" => r.trials,
    "of_which_capped" => r.capped,
    "paper_trials" => r.paper,
});

/// The headline of a study over its trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Headline {
    /// Trials run.
    pub trials: usize,
    /// Executions run.
    pub executions: usize,
    /// Executions that succeeded (against the task's target).
    pub successes: usize,
    /// ... by the paper's definition (against the final correction round).
    pub successes_ref: usize,
    /// Final object error from the target, mean and sample standard deviation, m.
    pub error_mean_m: f64,
    /// See `error_mean_m`.
    pub error_std_m: f64,
    /// Final object error from the reference, mean and std, m.
    pub error_ref_mean_m: f64,
    /// See `error_ref_mean_m`.
    pub error_ref_std_m: f64,
    /// Correction rounds per trial: mean, least, most.
    pub rounds_mean: f64,
    /// See `rounds_mean`.
    pub rounds_min: usize,
    /// See `rounds_mean`.
    pub rounds_max: usize,
    /// Trials whose corrections never gave a succeeding execution.
    pub capped: usize,
    /// Trials whose negative control (the uncorrected execution) succeeded.
    pub control_successes: usize,
}

/// One row of summary.csv: ours beside the paper's.
struct SummaryRow<'a> {
    name: &'a str,
    headline: Headline,
    paper: (f64, f64),
}

crate::csv_record!(SummaryRow<'_> as r {
    "experiment" => r.name,
    "trials" => r.headline.trials,
    "executions" => r.headline.executions,
    "successes" => r.headline.successes,
    "successes_ref" => r.headline.successes_ref,
    "final_err_mean_m" => r.headline.error_mean_m,
    "final_err_std_m" => r.headline.error_std_m,
    "final_err_ref_mean_m" => r.headline.error_ref_mean_m,
    "final_err_ref_std_m" => r.headline.error_ref_std_m,
    "paper_mean_m" => r.paper.0,
    "paper_std_m" => r.paper.1,
    "correction_rounds_mean" => r.headline.rounds_mean,
    "correction_rounds_min" => r.headline.rounds_min,
    "correction_rounds_max" => r.headline.rounds_max,
    "capped_trials" => r.headline.capped,
    "control_successes" => r.headline.control_successes,
});

/// A whole study: its trials, the paper's numbers, the parameters.
#[derive(Debug, Clone)]
pub struct ExperimentReport<'a> {
    /// The study's name.
    pub name: &'a str,
    /// Its trials, in order.
    pub outcomes: Vec<TrialOutcome>,
    /// The paper's final error, mean and std, m.
    pub paper: (f64, f64),
    /// The figure's title.
    pub figure_title: &'a str,
    /// The series of trial 0 drawn solid in the figure (the demonstrations are dashed).
    pub figure_solid: &'a str,
    /// The paper's correction rounds per trial: (rounds, trials), of its 5 trials.
    pub paper_rounds: &'a [(usize, usize)],
}

impl ExperimentReport<'_> {
    /// Executions, successes, error mean and std, correction rounds per trial.
    pub fn headline(&self) -> Headline {
        let all = || self.outcomes.iter().flat_map(|o| &o.executions);
        let errs: Vec<f64> = all().map(|e| e.error_m).collect();
        let refs: Vec<f64> = all().map(|e| e.error_ref_m).collect();
        let (m, s) = mean_std(&errs);
        let (mr, sr) = mean_std(&refs);
        let trials = || self.outcomes.iter().map(|o| &o.trial);
        let rounds: Vec<f64> = trials().map(|t| t.correction_rounds as f64).collect();
        Headline {
            trials: self.outcomes.len(),
            executions: errs.len(),
            successes: all().filter(|e| e.success).count(),
            successes_ref: all().filter(|e| e.success_ref).count(),
            error_mean_m: m,
            error_std_m: s,
            error_ref_mean_m: mr,
            error_ref_std_m: sr,
            rounds_mean: mean_std(&rounds).0,
            rounds_min: trials().map(|t| t.correction_rounds).min().unwrap_or(0),
            rounds_max: trials().map(|t| t.correction_rounds).max().unwrap_or(0),
            capped: trials().filter(|t| t.capped).count(),
            control_successes: trials().filter(|t| t.control_success).count(),
        }
    }

    /// The figure: per arm, x, y and z against time (the demonstrations dashed, the
    /// `figure_solid` series of trial 0 solid), the stiffness and the external force.
    pub fn figure(&self) -> Figure {
        let Some(first) = self.outcomes.first() else {
            return Figure {
                columns: 1,
                panel_size: (400, 300),
                panels: Vec::new(),
            };
        };
        let mut panels = Vec::new();
        let colors: [Rgb; 2] = [BLUE, RED];
        type Quantity = fn(&LogRow) -> f64;
        let quantities: [(Quantity, &str, bool); 5] = [
            (|r| r.pos[0], "x (m)", false),
            (|r| r.pos[1], "y (m)", false),
            (|r| r.pos[2], "z (m)", false),
            (|r| r.k_lin_n_per_m, "stiffness (N/m)", true),
            (|r| r.f_ext_n, "|F_ext| (N)", true),
        ];
        for (value, label, solid_only) in quantities {
            let mut layers = Vec::new();
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            let mut t_max: f64 = 1.0;
            for (name, rows) in &first.series {
                let solid = *name == self.figure_solid;
                if !solid && (!name.starts_with("demo") || solid_only) {
                    continue;
                }
                for (a, side) in Side::BOTH.iter().enumerate() {
                    // A one-arm demonstration shows only the demonstrated arm.
                    if !(solid || name.ends_with(side.name()) || name.ends_with("both")) {
                        continue;
                    }
                    let pts = series_points(rows, *side, value);
                    for &(t, v) in &pts {
                        lo = lo.min(v);
                        hi = hi.max(v);
                        t_max = t_max.max(t);
                    }
                    if pts.is_empty() {
                        continue;
                    }
                    layers.push(Layer::Line {
                        points: pts,
                        color: colors[a],
                        width: if solid { 2 } else { 1 },
                        dashed: !solid,
                        label: None,
                    });
                }
            }
            if !lo.is_finite() {
                lo = 0.0;
                hi = 1.0;
            }
            let pad = ((hi - lo) * 0.05)
                .max(0.05 * hi.abs().max(lo.abs()))
                .max(1e-3);
            panels.push(Panel {
                title: format!("{}: {label} (blue left, red right)", self.figure_title),
                x_label: "t (s)".to_owned(),
                y_label: label.to_owned(),
                x_range: (0.0, t_max),
                y_range: (lo - pad, hi + pad),
                layers,
            });
        }
        Figure {
            columns: 1,
            panel_size: (900, 220),
            panels,
        }
    }

    /// Writes the study into `dir`: trials.csv, executions.csv, summary.csv, the trials'
    /// files, `<name>.svg/png` and manifest.json with `parameters`.
    pub fn write(&self, dir: &Path, parameters: &impl serde::Serialize) -> Result<(), ReportError> {
        for o in &self.outcomes {
            let trial_dir = dir.join(o.dir());
            std::fs::create_dir_all(&trial_dir).map_err(|e| IoError::new(&trial_dir, e))?;
            for (name, rec) in &o.recordings {
                write_atomic(&trial_dir.join(format!("{name}.csv")), &rec.to_csv_fixed(6))?;
            }
            for (j, log) in o.execution_logs.iter().enumerate() {
                write_atomic(
                    &trial_dir.join(format!("execution_{j}.csv")),
                    &series_csv(log),
                )?;
            }
        }
        let rows: Vec<TrialRow> = self.outcomes.iter().map(TrialRow).collect();
        csv::write(&dir.join("trials.csv"), &rows)?;
        let executions: Vec<&ExecutionRecord> =
            self.outcomes.iter().flat_map(|o| &o.executions).collect();
        csv::write(&dir.join("executions.csv"), &executions)?;
        let summary = [SummaryRow {
            name: self.name,
            headline: self.headline(),
            paper: self.paper,
        }];
        csv::write(&dir.join("summary.csv"), &summary)?;
        let paper = |k: usize| {
            self.paper_rounds
                .iter()
                .filter(|(r, _)| *r == k)
                .map(|(_, n)| n)
                .sum::<usize>()
        };
        let most = self
            .outcomes
            .iter()
            .map(|o| o.trial.correction_rounds)
            .chain(self.paper_rounds.iter().map(|(r, _)| *r))
            .max()
            .unwrap_or(0);
        let rounds: Vec<RoundsRow> = (0..=most)
            .map(|k| {
                let with = || {
                    self.outcomes
                        .iter()
                        .filter(move |o| o.trial.correction_rounds == k)
                };
                RoundsRow {
                    rounds: k,
                    trials: with().count(),
                    capped: with().filter(|o| o.trial.capped).count(),
                    paper: paper(k),
                }
            })
            .collect();
        csv::write(&dir.join("rounds.csv"), &rounds)?;
        let safety: Vec<SafetyRow> = self
            .outcomes
            .iter()
            .flat_map(|o| o.safety.iter().cloned())
            .collect();
        crate::experiment::safety::write(dir, &safety)?;
        self.figure().write(dir, self.name)?;
        crate::io::write_manifest(dir, self.name, parameters)?;
        Ok(())
    }
}

/// Why a study's report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
}

/// (t, value) of one arm's rows, the time counted from that arm's first row.
fn series_points(rows: &[LogRow], side: Side, value: fn(&LogRow) -> f64) -> Vec<(f64, f64)> {
    let mine: Vec<&LogRow> = rows.iter().filter(|r| r.arm == side).collect();
    let t0 = mine.first().map_or(0.0, |r| r.t_s);
    mine.iter().map(|r| (r.t_s - t0, value(r))).collect()
}
