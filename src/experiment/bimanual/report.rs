//! What a dual-arm study writes, typed until written: per trial, the demonstrations and
//! corrections (our recording CSV, each arm in its base frame, as the policies use them) and
//! one time series per execution (world frame); `trials.csv`, `executions.csv`, `summary.csv`
//! (ours beside the paper's), a figure in the style of the paper's Figs. 7–9, and
//! `manifest.json`.

use std::path::Path;

use nalgebra::Vector3;

use super::rounds::Rounds;
use crate::execution::log::series_csv;
use crate::execution::{LogRow, QposFrame, SessionResult};
use crate::experiment::plot::{Figure, FigureError, Layer, Panel, Rgb, BLUE, RED};
use crate::experiment::safety::SafetyRow;
use crate::experiment::stats::mean_std;
use crate::io::{csv, write_atomic, IoError};
use crate::policy::Recording;
use crate::robot::Side;
use crate::teacher::{failure_names, Verdict};

/// One row of trials.csv. Fields a study does not have stay empty.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialRecord {
    /// The trial's index.
    pub trial: usize,
    /// Offset of the object's start from its nominal pose during teaching, m.
    pub object_dx_m: f64,
    /// See `object_dx_m`.
    pub object_dy_m: f64,
    /// Correction rounds the teacher gave (an outcome: one per failed execution).
    pub correction_rounds: usize,
    /// Per round, what failed before it (`+` between failures, `;` between rounds).
    pub round_triggers: String,
    /// Per round, the behaviours the teacher used.
    pub round_kinds: String,
    /// Per round, what failed in the correction run itself (the object handled with the
    /// teacher's help).
    pub round_failures: String,
    /// Whether the last execution before the trial's executions still failed (the round cap
    /// reached, or no correction for what failed): a failed trial.
    pub capped: bool,
    /// The negative control (the uncorrected execution): did it succeed?
    pub control_success: bool,
    /// ... its final object error from the task's target, m.
    pub control_error_m: f64,
    /// ... what failed.
    pub control_failures: String,
    /// ... right minus left arrival time at the object, s.
    pub control_arrival_gap_s: Option<f64>,
    /// The last check execution's arrival gap, s.
    pub arrival_gap_after_s: Option<f64>,
    /// The final correction round's final object position (the paper's reference; the
    /// uncorrected execution's when there was no round), world frame, m.
    pub reference: [f64; 3],
    /// That reference's distance from the task's target, m.
    pub reference_error_m: f64,
    /// Its tilt from upright, degrees.
    pub reference_tilt_deg: f64,
    /// The demonstration executed in its own scene (crate_sync: the crate on the table):
    /// final object error from that scene's target, m.
    pub demo_check_error_m: Option<f64>,
    /// Smallest stiffness factor β while an arm was dragged back to the start.
    pub drag_beta_min: Option<f64>,
    /// How far the time belief jumped back when an arm was dragged to the start, s.
    pub drag_belief_jump_s: Option<f64>,
}

impl TrialRecord {
    /// The record of trial `trial` (the object put down at `offset` from nominal for the
    /// teaching) from its correction rounds.
    pub fn of_rounds(trial: usize, offset: Vector3<f64>, r: &Rounds) -> TrialRecord {
        let reference = r.reference.as_ref().unwrap_or(&r.control);
        TrialRecord {
            trial,
            object_dx_m: offset.x,
            object_dy_m: offset.y,
            correction_rounds: r.rounds.len(),
            round_triggers: r.triggers(),
            round_kinds: r.kinds(),
            round_failures: r.during(),
            capped: r.capped,
            control_success: r.control.success(),
            control_error_m: r.control.error_m,
            control_failures: failure_names(&r.control.failures),
            control_arrival_gap_s: r.control.arrival_gap_s,
            arrival_gap_after_s: r.last.arrival_gap_s,
            reference: reference.final_pos.into(),
            reference_error_m: reference.error_m,
            reference_tilt_deg: reference.tilt_rad.to_degrees(),
            ..TrialRecord::default()
        }
    }
}

/// One row of executions.csv.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExecutionRecord {
    /// The trial.
    pub trial: usize,
    /// The execution within it.
    pub execution: usize,
    /// Offset of the object's start from its nominal pose, m.
    pub object_dx_m: f64,
    /// See `object_dx_m`.
    pub object_dy_m: f64,
    /// Turn of the object about z from its nominal pose, degrees.
    pub object_yaw_deg: f64,
    /// Final object position, world frame, m.
    pub final_pos: [f64; 3],
    /// Distance of the final object position from the task's target, m.
    pub error_m: f64,
    /// ... from the trial's reference (the final correction round's, the paper's), m.
    pub error_ref_m: f64,
    /// Success: within the radius of the target, upright, nothing else failed.
    pub success: bool,
    /// The paper's definition: within the radius of the reference and upright.
    pub success_ref: bool,
    /// Final tilt from upright, degrees.
    pub tilt_deg: f64,
    /// What failed (`+` between failures).
    pub failures: String,
    /// Right minus left arrival time at the object, s.
    pub arrival_gap_s: Option<f64>,
    /// Largest slip of the object in the grasp, m.
    pub max_slip_m: f64,
    /// Highest lift of the object, m.
    pub max_lift_m: f64,
    /// The execution's duration, s.
    pub duration_s: f64,
}

crate::csv_record!(ExecutionRecord as e {
    "trial" => e.trial,
    "execution" => e.execution,
    "object_dx_m" => e.object_dx_m,
    "object_dy_m" => e.object_dy_m,
    "object_yaw_deg" => e.object_yaw_deg,
    "final_x_m" => e.final_pos[0],
    "final_y_m" => e.final_pos[1],
    "final_z_m" => e.final_pos[2],
    "error_m" => e.error_m,
    "error_ref_m" => e.error_ref_m,
    "success" => e.success,
    "success_ref" => e.success_ref,
    "tilt_deg" => e.tilt_deg,
    "failures" => e.failures.as_str(),
    "arrival_gap_s" => e.arrival_gap_s,
    "max_slip_m" => e.max_slip_m,
    "max_lift_m" => e.max_lift_m,
    "duration_s" => e.duration_s,
});

impl ExecutionRecord {
    /// The record of execution `execution` of trial `trial`, the object put down at
    /// `offset` (m) and `yaw` (rad) from nominal, judged in `verdict`, measured also against
    /// `reference` with the verdict's radius and tilt limit.
    pub fn new(
        (trial, execution): (usize, usize),
        (offset, yaw): (Vector3<f64>, f64),
        verdict: &Verdict,
        reference: [f64; 3],
        (radius_m, tilt_max_rad): (f64, f64),
    ) -> ExecutionRecord {
        let error_ref_m = (verdict.final_pos - Vector3::from(reference)).norm();
        ExecutionRecord {
            trial,
            execution,
            object_dx_m: offset.x,
            object_dy_m: offset.y,
            object_yaw_deg: yaw.to_degrees(),
            final_pos: verdict.final_pos.into(),
            error_m: verdict.error_m,
            error_ref_m,
            success: verdict.success(),
            success_ref: verdict.near(&Vector3::from(reference), radius_m, tilt_max_rad),
            tilt_deg: verdict.tilt_rad.to_degrees(),
            failures: failure_names(&verdict.failures),
            arrival_gap_s: verdict.arrival_gap_s,
            max_slip_m: verdict.max_slip_m,
            max_lift_m: verdict.max_lift_m,
            duration_s: verdict.duration_s,
        }
    }
}

/// Everything one trial produced: the fragment of a trial unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialOutcome {
    /// The trial's record.
    pub trial: TrialRecord,
    /// Its executions' records.
    pub executions: Vec<ExecutionRecord>,
    /// The demonstrations and corrections, by name (trial_K/NAME.csv).
    pub recordings: Vec<(String, Recording)>,
    /// Each execution's time series (trial_K/execution_J.csv), execution phase only.
    pub execution_logs: Vec<Vec<LogRow>>,
    /// Time series for the figure (trial 0 only), by name, execution phase only.
    pub series: Vec<(String, Vec<LogRow>)>,
    /// The runs of trial 0 its video shows, in order (trial_0/runs/NAME/; empty otherwise).
    /// Fragments written before replays existed read as empty.
    #[serde(default)]
    pub replays: Vec<ReplayRun>,
    /// The safety peaks of every session of the trial, per arm (safety.csv).
    #[serde(default)]
    pub safety: Vec<SafetyRow>,
    /// Every session of the trial, kept as run folders when the study keeps every run
    /// (`protocol.keep_every_run`; empty otherwise; see [`super::kept`]).
    #[serde(default)]
    pub kept: Vec<super::kept::KeptRun>,
    /// Whether [`TrialOutcome::keep`] keeps sessions (set by the study from
    /// `protocol.keep_every_run`).
    #[serde(skip)]
    pub keep_all_runs: bool,
}

/// A run of trial 0 kept for the study's video and for `simple render`: the scene preset it
/// ran in, its whole log (approach included) and the scene's joint positions at the log's
/// instants.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReplayRun {
    /// Its folder's name, trial_0/runs/NAME.
    pub name: String,
    /// What it shows, for the video's overlay.
    pub title: String,
    /// The `scene::SceneParams` preset it ran in (e.g. "crate").
    pub scene: String,
    /// Its log, both arms, approach included.
    pub log: Vec<LogRow>,
    /// The scene's `qpos` at the log's instants.
    pub frames: Vec<QposFrame>,
}

/// The execution phase of a session log.
fn executed(log: &[LogRow]) -> Vec<LogRow> {
    log.iter()
        .filter(|r| r.phase != crate::execution::Phase::Approach)
        .copied()
        .collect()
}

impl TrialOutcome {
    /// An empty outcome of trial `trial`.
    pub fn new(trial: usize) -> TrialOutcome {
        TrialOutcome {
            trial: TrialRecord {
                trial,
                ..TrialRecord::default()
            },
            executions: Vec::new(),
            recordings: Vec::new(),
            execution_logs: Vec::new(),
            series: Vec::new(),
            replays: Vec::new(),
            safety: Vec::new(),
            kept: Vec::new(),
            keep_all_runs: false,
        }
    }

    /// Keeps the safety peaks of a session of this trial (every trial: safety.csv).
    pub fn safety(&mut self, run: &str, result: &SessionResult) {
        self.safety.extend(crate::experiment::safety::session_rows(
            Some(self.trial.trial),
            run,
            result,
        ));
    }

    /// Whether this trial keeps runs for the video (trial 0 only), so that a study can run a
    /// session only the video needs.
    pub fn keeps_replays(&self) -> bool {
        self.trial.trial == 0
    }

    /// Keeps a session for the video (trial 0 only), in the order the video shows them.
    pub fn replay(&mut self, name: &str, title: &str, scene: &str, result: &SessionResult) {
        self.replay_until(name, title, scene, result, f64::INFINITY);
    }

    /// [`TrialOutcome::replay`] of the part of a session up to simulation time `until_s`.
    pub fn replay_until(
        &mut self,
        name: &str,
        title: &str,
        scene: &str,
        result: &SessionResult,
        until_s: f64,
    ) {
        if !self.keeps_replays() {
            return;
        }
        self.replays.push(ReplayRun {
            name: name.to_owned(),
            title: title.to_owned(),
            scene: scene.to_owned(),
            log: result
                .log
                .iter()
                .filter(|r| r.t_s <= until_s)
                .copied()
                .collect(),
            frames: result
                .frames
                .iter()
                .filter(|f| f.t_s <= until_s)
                .cloned()
                .collect(),
        });
    }

    /// Keeps a teaching or correction session's log for the figure (trial 0 only).
    pub fn series(&mut self, name: &str, log: &[LogRow]) {
        if self.trial.trial == 0 {
            self.series.push((name.to_owned(), executed(log)));
        }
    }

    /// A demonstration or correction recording, as trial_K/NAME.csv.
    pub fn recording(&mut self, name: &str, rec: &Recording) {
        self.recordings.push((name.to_owned(), rec.clone()));
    }

    /// Execution `j`'s time series: kept as trial_K/execution_J.csv if `keep` (the
    /// protocol's `time_series`), and execution 0's for the figure either way.
    pub fn execution_log(&mut self, j: usize, log: &[LogRow], keep: bool) {
        if j == 0 {
            self.series("execution_0", log);
        }
        if keep {
            self.execution_logs.push(executed(log));
        }
    }

    fn dir(&self) -> String {
        format!("trial_{}", self.trial.trial)
    }
}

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
