//! What a dual-arm experiment writes: per trial, the demonstrations and corrections (our
//! recording CSV, each arm in its base frame, as the policies use them) and one time series per
//! execution (world frame); `trials.csv`, `executions.csv`, `summary.csv` (ours beside the
//! paper's), a figure in the style of the paper's Figs. 7–9, and `manifest.json`.

use std::path::Path;

use nalgebra::Vector3;

use super::{Observed, SUCCESS_RADIUS_M};
use crate::experiment::output::{exact, write_manifest, CsvTable};
use crate::experiment::plot::{Figure, Layer, Panel, Rgb, BLUE, RED};
use crate::io::write_atomic;
use crate::policy::Recording;

/// The columns of an execution's time series (a subset of the session log).
pub const SERIES_COLUMNS: [&str; 17] = [
    "t_s",
    "arm",
    "x_m",
    "y_m",
    "z_m",
    "goal_x_m",
    "goal_y_m",
    "goal_z_m",
    "k_lin_n_per_m",
    "beta",
    "time_belief_s",
    "f_ext_n",
    "gripper_m",
    "phase",
    "object_x_m",
    "object_y_m",
    "object_z_m",
];

/// One row of trials.csv. Fields an experiment does not have stay empty.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialRecord {
    pub trial: usize,
    /// Offset of the object's start from its nominal pose during teaching, m.
    pub object_dx_m: f64,
    pub object_dy_m: f64,
    pub correction_rounds: usize,
    pub sync_rounds: Option<usize>,
    pub press_rounds: Option<usize>,
    /// The uncorrected execution: its final object error from the task's target, m.
    pub uncorrected_error_m: Option<f64>,
    pub uncorrected_success: Option<bool>,
    /// Right minus left time of reaching the object, before and after the corrections, s.
    pub reach_gap_before_s: Option<f64>,
    pub reach_gap_after_s: Option<f64>,
    /// The final correction round's final object position, world frame, m.
    pub reference: [f64; 3],
    /// Smallest stiffness factor β while an arm was dragged back to the start.
    pub drag_beta_min: Option<f64>,
    /// How far the time belief jumped back when an arm was dragged to the start, s.
    pub drag_belief_jump_s: Option<f64>,
}

/// One row of executions.csv.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExecutionRecord {
    pub trial: usize,
    pub execution: usize,
    /// Offset of the object's start from its nominal pose, m.
    pub object_dx_m: f64,
    pub object_dy_m: f64,
    pub final_x_m: f64,
    pub final_y_m: f64,
    pub final_z_m: f64,
    /// Distance of the final object position from the trial's reference, m.
    pub error_m: f64,
    pub success: bool,
    pub reach_gap_s: Option<f64>,
    pub max_slip_m: f64,
    pub duration_s: f64,
}

impl ExecutionRecord {
    pub fn new(
        trial: usize,
        execution: usize,
        offset: Vector3<f64>,
        seen: &Observed,
        reference: [f64; 3],
        reach_gap_s: Option<f64>,
    ) -> ExecutionRecord {
        let error_m = (seen.object_end - Vector3::from(reference)).norm();
        ExecutionRecord {
            trial,
            execution,
            object_dx_m: offset.x,
            object_dy_m: offset.y,
            final_x_m: seen.object_end.x,
            final_y_m: seen.object_end.y,
            final_z_m: seen.object_end.z,
            error_m,
            success: error_m < SUCCESS_RADIUS_M,
            reach_gap_s,
            max_slip_m: seen.max_slip_m,
            duration_s: seen.duration_s,
        }
    }
}

/// Everything one trial produced.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialOutcome {
    pub experiment: String,
    pub trial: TrialRecord,
    pub executions: Vec<ExecutionRecord>,
    /// Files of the trial, relative to the experiment's folder, and their text.
    pub files: Vec<(String, String)>,
    /// Time series for the figure (trial 0 only): name, table.
    pub series: Vec<(String, CsvTable)>,
}

impl TrialOutcome {
    pub fn new(experiment: &str, trial: usize) -> TrialOutcome {
        TrialOutcome {
            experiment: experiment.to_owned(),
            trial: TrialRecord {
                trial,
                ..TrialRecord::default()
            },
            executions: Vec::new(),
            files: Vec::new(),
            series: Vec::new(),
        }
    }

    fn dir(&self) -> String {
        format!("trial_{}", self.trial.trial)
    }

    /// Keeps a teaching or correction session's log for the figure (trial 0 only).
    pub fn series(&mut self, name: &str, log: &CsvTable) {
        if self.trial.trial == 0 {
            self.series.push((name.to_owned(), compact(log)));
        }
    }

    /// A demonstration or correction recording, as trial_K/NAME.csv.
    pub fn recording(&mut self, name: &str, rec: &Recording) {
        let text = String::from_utf8_lossy(&rec.to_csv_fixed(6)).into_owned();
        self.files
            .push((format!("{}/{name}.csv", self.dir()), text));
    }

    /// Execution j's time series, as trial_K/execution_J.csv (and for the figure).
    pub fn execution_log(&mut self, j: usize, log: &CsvTable) {
        let table = compact(log);
        let text = String::from_utf8_lossy(&table.to_bytes()).into_owned();
        self.files
            .push((format!("{}/execution_{j}.csv", self.dir()), text));
        if j == 0 {
            self.series("execution_0", log);
        }
    }
}

/// The execution phase of a session log, in the [`SERIES_COLUMNS`] it has.
pub fn compact(log: &CsvTable) -> CsvTable {
    let phase = log.column("phase");
    log.filter(|r| phase.is_none_or(|k| r[k] != "approach"))
        .select(&SERIES_COLUMNS)
}

/// A whole experiment: its trials, the paper's numbers, the parameters.
#[derive(Debug, Clone)]
pub struct ExperimentReport {
    pub name: String,
    pub outcomes: Vec<TrialOutcome>,
    /// The paper's final error, mean and std, m.
    pub paper: (f64, f64),
    pub params: serde_json::Value,
    pub figure_title: String,
    /// The series of trial 0 drawn solid in the figure (the demonstrations are dashed).
    pub figure_solid: String,
}

/// Mean and sample standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

fn opt<T: ToString>(v: Option<T>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

fn opt_f(v: Option<f64>) -> String {
    v.map_or(String::new(), exact)
}

impl ExperimentReport {
    pub fn trials_table(&self) -> CsvTable {
        let mut t = CsvTable::new(&[
            "trial",
            "object_dx_m",
            "object_dy_m",
            "correction_rounds",
            "sync_rounds",
            "press_rounds",
            "uncorrected_error_m",
            "uncorrected_success",
            "reach_gap_before_s",
            "reach_gap_after_s",
            "reference_x_m",
            "reference_y_m",
            "reference_z_m",
            "drag_beta_min",
            "drag_belief_jump_s",
            "executions",
            "successes",
        ]);
        for o in &self.outcomes {
            let r = &o.trial;
            t.push(vec![
                r.trial.to_string(),
                exact(r.object_dx_m),
                exact(r.object_dy_m),
                r.correction_rounds.to_string(),
                opt(r.sync_rounds),
                opt(r.press_rounds),
                opt_f(r.uncorrected_error_m),
                opt(r.uncorrected_success),
                opt_f(r.reach_gap_before_s),
                opt_f(r.reach_gap_after_s),
                exact(r.reference[0]),
                exact(r.reference[1]),
                exact(r.reference[2]),
                opt_f(r.drag_beta_min),
                opt_f(r.drag_belief_jump_s),
                o.executions.len().to_string(),
                o.executions
                    .iter()
                    .filter(|e| e.success)
                    .count()
                    .to_string(),
            ]);
        }
        t
    }

    pub fn executions_table(&self) -> CsvTable {
        let mut t = CsvTable::new(&[
            "trial",
            "execution",
            "object_dx_m",
            "object_dy_m",
            "final_x_m",
            "final_y_m",
            "final_z_m",
            "error_m",
            "success",
            "reach_gap_s",
            "max_slip_m",
            "duration_s",
        ]);
        for e in self.outcomes.iter().flat_map(|o| &o.executions) {
            t.push(vec![
                e.trial.to_string(),
                e.execution.to_string(),
                exact(e.object_dx_m),
                exact(e.object_dy_m),
                exact(e.final_x_m),
                exact(e.final_y_m),
                exact(e.final_z_m),
                exact(e.error_m),
                e.success.to_string(),
                opt_f(e.reach_gap_s),
                exact(e.max_slip_m),
                exact(e.duration_s),
            ]);
        }
        t
    }

    /// (executions, successes, error mean, error std, correction rounds mean).
    pub fn headline(&self) -> (usize, usize, f64, f64, f64) {
        let errs: Vec<f64> = self
            .outcomes
            .iter()
            .flat_map(|o| &o.executions)
            .map(|e| e.error_m)
            .collect();
        let ok = self
            .outcomes
            .iter()
            .flat_map(|o| &o.executions)
            .filter(|e| e.success)
            .count();
        let (m, s) = mean_std(&errs);
        let rounds: Vec<f64> = self
            .outcomes
            .iter()
            .map(|o| o.trial.correction_rounds as f64)
            .collect();
        (errs.len(), ok, m, s, mean_std(&rounds).0)
    }

    pub fn summary_table(&self) -> CsvTable {
        let mut t = CsvTable::new(&[
            "experiment",
            "executions",
            "successes",
            "final_err_mean_m",
            "final_err_std_m",
            "paper_mean_m",
            "paper_std_m",
            "correction_rounds_mean",
        ]);
        let (n, ok, m, s, rounds) = self.headline();
        t.push(vec![
            self.name.clone(),
            n.to_string(),
            ok.to_string(),
            exact(m),
            exact(s),
            exact(self.paper.0),
            exact(self.paper.1),
            exact(rounds),
        ]);
        t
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
        let quantities = [
            ("x_m", "x (m)"),
            ("y_m", "y (m)"),
            ("z_m", "z (m)"),
            ("k_lin_n_per_m", "stiffness (N/m)"),
            ("f_ext_n", "|F_ext| (N)"),
        ];
        for (col, label) in quantities {
            let mut layers = Vec::new();
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            let mut t_max: f64 = 1.0;
            for (name, table) in &first.series {
                let solid = *name == self.figure_solid;
                if !solid && !name.starts_with("demo") {
                    continue;
                }
                if !solid && (col == "k_lin_n_per_m" || col == "f_ext_n") {
                    continue;
                }
                for (a, arm) in ["left", "right"].iter().enumerate() {
                    // A one-arm demonstration shows only the demonstrated arm.
                    if !(solid || name.ends_with(arm) || name.ends_with("both")) {
                        continue;
                    }
                    let pts = series_points(table, arm, col);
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
}

/// (t, value) of one arm's column, the time counted from that arm's first row.
fn series_points(table: &CsvTable, arm: &str, col: &str) -> Vec<(f64, f64)> {
    let (Some(ti), Some(ai), Some(ci)) =
        (table.column("t_s"), table.column("arm"), table.column(col))
    else {
        return Vec::new();
    };
    let rows: Vec<&Vec<String>> = table.rows().iter().filter(|r| r[ai] == arm).collect();
    let t0 = rows
        .first()
        .and_then(|r| r[ti].parse::<f64>().ok())
        .unwrap_or(0.0);
    rows.iter()
        .filter_map(|r| Some((r[ti].parse::<f64>().ok()? - t0, r[ci].parse::<f64>().ok()?)))
        .collect()
}

/// Writes the experiment into `dir`: trials.csv, executions.csv, summary.csv, the trials'
/// files, figure.svg/png and manifest.json.
pub fn write_experiment(dir: &Path, report: &ExperimentReport) -> Result<(), String> {
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::create_dir_all(dir).map_err(io)?;
    for o in &report.outcomes {
        for (rel, text) in &o.files {
            let path = dir.join(rel);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(io)?;
            }
            write_atomic(&path, text.as_bytes()).map_err(io)?;
        }
    }
    report
        .trials_table()
        .write(&dir.join("trials.csv"))
        .map_err(io)?;
    report
        .executions_table()
        .write(&dir.join("executions.csv"))
        .map_err(io)?;
    report
        .summary_table()
        .write(&dir.join("summary.csv"))
        .map_err(io)?;
    report.figure().write(dir, &report.name)?;
    write_manifest(dir, &report.name, &report.params).map_err(io)?;
    Ok(())
}
