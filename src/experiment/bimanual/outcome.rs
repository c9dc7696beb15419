//! What a trial of a dual-arm study produced, typed until written: its record (a row of
//! trials.csv), its executions' records (executions.csv), its recordings and time series, the
//! runs its video replays, its safety peaks, and the sessions it keeps as run folders
//! ([`KeptRun`], what each was: [`RunKind`], and how the person judged it: [`RunVerdict`]).

use nalgebra::Vector3;

use crate::execution::{LogRow, QposFrame, SessionResult};
use crate::experiment::safety::SafetyRow;
use crate::policy::Recording;
use crate::teacher::{failure_names, Person, Verdict};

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
    pub kept: Vec<KeptRun>,
    /// Whether [`TrialOutcome::keep`] keeps sessions (set by the study from
    /// `protocol.keep_every_run`).
    #[serde(skip)]
    pub keep_all_runs: bool,
    /// The person who taught and corrected the trial (None: the ideal observer of
    /// `people.ideal`).
    #[serde(default)]
    pub person: Option<Person>,
    /// Their moment to hold the early arm, m from the object (crate_async), as they chose it.
    #[serde(default)]
    pub hold_near_m: Option<f64>,
    /// ... and to press, m (crate_async), as they first chose it.
    #[serde(default)]
    pub press_near_m: Option<f64>,
    /// The person's time on the trial ([`TrialOutcome::keep`] adds every session up).
    #[serde(default)]
    pub person_time: PersonTime,
}

/// A person's time on one trial, on the session clock: what a user of the method spends.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonTime {
    /// With a hand on an arm, s: in the demonstrations and the correction rounds, the longer
    /// of the two hands' engaged times of each session.
    pub hands_on_s: f64,
    /// From the first demonstration's start to the end of the last check they watch, s: the
    /// demonstrations, the uncorrected execution, every correction round and the check after
    /// it, each session's length (the time between sessions, the object put back by hand, is
    /// not counted; the final executions measure the policy, not the person's cost).
    pub watched_s: f64,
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
            person: None,
            hold_near_m: None,
            press_near_m: None,
            person_time: PersonTime::default(),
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

    pub(super) fn dir(&self) -> String {
        format!("trial_{}", self.trial.trial)
    }
}

/// What a run was, for a learner choosing its episodes.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum RunKind {
    /// Kinesthetic teaching: the teacher moved the arm in teaching mode.
    Demonstration,
    /// Active teaching: the policy executed while the teacher corrected it; its recording is
    /// the new demonstration.
    Correction,
    /// An autonomous run of an intermediate policy: the uncorrected negative control, the
    /// check after each correction round, the demonstration executed where it was taught.
    Attempt,
    /// An autonomous execution of the final policy (or a `simple execute` run).
    Execution,
}

impl RunKind {
    /// Every kind, in the order above.
    pub const ALL: [RunKind; 4] = [
        RunKind::Demonstration,
        RunKind::Correction,
        RunKind::Attempt,
        RunKind::Execution,
    ];

    /// The kind's name in manifests and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            RunKind::Demonstration => "demonstration",
            RunKind::Correction => "correction",
            RunKind::Attempt => "attempt",
            RunKind::Execution => "execution",
        }
    }

    /// The kind named `name`.
    pub fn parse(name: &str) -> Option<RunKind> {
        RunKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind of a study's run from its folder name, for folders written before manifests
    /// named it: `demo_check` and `uncorrected`, `after_correction_K` are attempts, other
    /// `demo_*` demonstrations, `correction_*` corrections, the rest executions.
    pub fn of_name(name: &str) -> RunKind {
        if name == "demo_check" || name == "uncorrected" || name.starts_with("after_correction") {
            RunKind::Attempt
        } else if name.starts_with("demo_") {
            RunKind::Demonstration
        } else if name.starts_with("correction") {
            RunKind::Correction
        } else {
            RunKind::Execution
        }
    }
}

/// How the person judged a run (`teacher::TaskJudge`), as its manifest records it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunVerdict {
    /// Nothing failed: the object ended upright within the radius of the task's target.
    pub success: bool,
    /// What failed (`+` between failures; empty for a success).
    pub failures: String,
    /// The object's final distance from the task's target, m.
    pub error_m: f64,
    /// Its final tilt from upright, degrees.
    pub tilt_deg: f64,
    /// Where it ended, world frame, m.
    pub final_pos: [f64; 3],
}

impl From<&Verdict> for RunVerdict {
    fn from(v: &Verdict) -> RunVerdict {
        RunVerdict {
            success: v.success(),
            failures: failure_names(&v.failures),
            error_m: v.error_m,
            tilt_deg: v.tilt_rad.to_degrees(),
            final_pos: v.final_pos.into(),
        }
    }
}

/// One kept session of a trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeptRun {
    /// Its name (the folder), scene, whole log and joint positions.
    pub run: ReplayRun,
    /// What it was.
    pub kind: RunKind,
    /// Its place among the trial's kept runs, from 0 (the order they ran in).
    pub order: usize,
    /// How the person judged it (None for a demonstration).
    pub verdict: Option<RunVerdict>,
}
