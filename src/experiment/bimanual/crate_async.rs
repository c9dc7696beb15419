//! Asynchronous crate picking (paper §V-A, Fig. 7): the teacher demonstrates the pick and
//! place with the right arm alone (slower), then with the left arm alone; executed together
//! the arms do not reach the crate at the same time and cannot hold it. Correction rounds:
//! first synchronisation ([`sync_guide`]: the teacher guides the arm that was early along the
//! path it executed, time-warped so that it completes each phase, reach, lifted, carried,
//! lowered, when the other arm did), repeated until every phase is completed within
//! [`AsyncParams::sync_tolerance_s`] by both arms; then pressing the plates inwards for a
//! firm grasp, repeated until the crate no longer slips. Each correction's recording of both
//! arms replaces the policy (as the authors' system).

use nalgebra::Vector3;

use std::path::Path;

use super::crate_task::{
    both, executed_path, plate_facing, reach_gap, run_crate, CrateExecutions, Observed, CRATE_BODY,
    CRATE_LIFT_M,
};
use super::objects::{jitter, place_free_body};
use super::report::{TrialOutcome, TrialRecord};
use super::teaching::{teach, teacher, Pose, Stroke};
use super::{CrateScene, Presentation, TaskError, TrialConfig};
use crate::execution::SessionResult;
use crate::experiment::study::{Plan, Study, StudyError, StudySummary};
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::{CRATE_PICK_X, CRATE_PLACE_X};
use crate::teacher::{path_at, Action, ActionKind, Teacher, Waypoint};

/// The study's own parameters (the `task` section of its configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AsyncTask {
    /// The right arm's demonstration speed relative to the left arm's (paper §V-A: it is
    /// slower; 0.7, our choice).
    pub right_speed_scale: f64,
    /// Synchronised: both arms complete every phase within this time of each other, s (our
    /// choice).
    pub sync_tolerance_s: f64,
    /// Most synchronisation rounds per trial.
    pub max_sync_rounds: usize,
    /// Pressing: the hand aims this far inwards of the attractor, m (its force saturates at
    /// the hand's limit).
    pub press_offset_m: f64,
    /// A firm grasp: the crate slips less than this relative to the plates while carried, m.
    pub firm_slip_m: f64,
    /// Most pressing rounds per trial (at least one is always given).
    pub max_press_rounds: usize,
    /// Where the plates stop in the single-arm demonstrations: this far outside the faces, m
    /// (a person touches the crate lightly with one plate; one plate cannot squeeze it).
    pub touch_gap_m: f64,
}

impl Default for AsyncTask {
    fn default() -> AsyncTask {
        AsyncTask {
            right_speed_scale: 0.7,
            sync_tolerance_s: 0.2,
            max_sync_rounds: 3,
            press_offset_m: 0.05,
            firm_slip_m: 0.01,
            max_press_rounds: 3,
            touch_gap_m: 0.003,
        }
    }
}

/// The study's complete configuration.
pub type AsyncConfig = TrialConfig<AsyncTask, CrateScene>;

/// The paper's result (§V-A): final crate position error over 25 executions, m.
pub const PAPER_ERROR_M: (f64, f64) = (0.021, 0.009);

/// The teacher's pick-and-place path for the plate on `side` around a crate centred at `c`:
/// above and beside the crate, beside it, against its face (`squeeze` m inside it; negative:
/// outside), lift 0.15 m, carry to the place x, lower, open and go to a rest pose.
pub fn crate_strokes(
    side: Side,
    c: Vector3<f64>,
    width: f64,
    squeeze: f64,
    lift: f64,
) -> Vec<Stroke> {
    let sy = side.y_sign();
    let half = width / 2.0;
    let rot = Some(plate_facing(side));
    let y = |gap: f64| c.y + sy * (half + gap);
    let at = |x: f64, gap: f64, z: f64| {
        Stroke::Move(Waypoint {
            pos: Vector3::new(x, y(gap), z),
            rot,
        })
    };
    let px = c.x + (CRATE_PLACE_X - CRATE_PICK_X);
    vec![
        at(c.x, 0.12, c.z + lift),
        at(c.x, 0.08, c.z),
        at(c.x, -squeeze, c.z),
        Stroke::Dwell(0.6),
        at(c.x, -squeeze, c.z + lift),
        at(px, -squeeze, c.z + lift),
        at(px, -squeeze, c.z + 0.003),
        Stroke::Dwell(0.6),
        at(px, 0.10, c.z),
        at(px + 0.10, 0.20, c.z + 0.25),
    ]
}

/// The arms' home pose in the crate scenes: beside and above the crate, the plate facing it.
pub fn crate_home(side: Side, nominal: Vector3<f64>) -> Pose {
    let sy = side.y_sign();
    (
        Vector3::new(nominal.x - 0.1, sy * 0.45, nominal.z + 0.2),
        plate_facing(side),
    )
}

/// The phases the teacher synchronises: reach, lifted, carried, lowered (letting go is not
/// a coordination problem).
const SYNC_EVENTS: usize = 4;

/// The largest time between the arms completing the same phase of the task, s.
pub fn worst_gap(seen: &Observed) -> Option<f64> {
    (0..SYNC_EVENTS)
        .map(|k| match (seen.events[0][k], seen.events[1][k]) {
            (Some(l), Some(r)) => Some((r - l).abs()),
            _ => None,
        })
        .try_fold(0.0f64, |m, g| g.map(|g| m.max(g)))
}

/// The teacher's synchronisation round, planned from the last execution: they take the arm
/// that reached the crate first and guide it along the path it took, at the pace of the
/// other arm, so that it completes every phase (reach, lifted, carried, lowered) when the
/// other does; they let go half a second after the last phase. Holding an arm still does
/// not delay it reliably: its time belief runs on while it is held in motion.
pub fn sync_guide(last: &SessionResult, seen: &Observed) -> Option<Action> {
    let early = match reach_gap(seen)? {
        g if g > 0.0 => 0,
        _ => 1,
    };
    let late = 1 - early;
    let path = executed_path(last, Side::BOTH[early]);
    let end = path.last()?.0;
    // The time warp: the late arm's phase times to the early arm's.
    let mut warp = vec![(0.0, 0.0)];
    for k in 0..SYNC_EVENTS {
        if let (Some(e), Some(l)) = (seen.events[early][k], seen.events[late][k]) {
            let prev = warp.last().copied().unwrap_or((0.0, 0.0));
            if l > prev.0 && e > prev.1 {
                warp.push((l, e));
            }
        }
    }
    let (t_last, e_last) = *warp.last()?;
    let release = t_last + 0.5;
    let w = |t: f64| -> f64 {
        if t >= t_last {
            return e_last + (t - t_last);
        }
        let k = warp.partition_point(|p| p.0 <= t).saturating_sub(1);
        let (a, b) = (warp[k], warp[k + 1]);
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    };
    let steps = (release * 50.0).ceil() as usize;
    let guided: Vec<(f64, Vector3<f64>)> = (0..=steps)
        .map(|k| {
            let t = k as f64 / 50.0;
            let pos = path_at(&path, w(t).min(end)).unwrap_or_default();
            (t, pos)
        })
        .collect();
    Some(Action {
        arm: early,
        start_s: 0.0,
        end_s: release,
        kind: ActionKind::Guide { path: guided },
    })
}

/// The nominal crate centre of a scene, world frame.
pub fn crate_center(model: &Model) -> Result<Vector3<f64>, TaskError> {
    let body = model.body(CRATE_BODY.0)?;
    Ok(Vector3::from(model.body_pos(body)))
}

/// One trial: teaching, corrections and `size.executions` executions.
pub fn run_trial(
    model: &Model,
    config: &AsyncConfig,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    let (p, size) = (&config.task, &config.protocol);
    let session = config.session(CRATE_BODY.0);
    let hand = config.teacher;
    let mut rng = Rng::for_unit(size.seed, "crate_async", trial as u64);
    let nominal = crate_center(model)?;
    let offset = jitter(&mut rng, config.scene.start_jitter_m);
    let c = nominal + offset;
    let crate_size = config.scene.crate_box.size;
    let mut out = TrialOutcome::new(trial);

    // Teaching: the right arm alone (slower), then the left arm alone.
    let mut demos: Vec<ArmDemo> = Vec::new();
    for side in [Side::Right, Side::Left] {
        let scale = if side == Side::Right {
            p.right_speed_scale
        } else {
            1.0
        };
        let t = teacher(&mut rng, hand, scale);
        let strokes = crate_strokes(side, c, crate_size[1], -p.touch_gap_m, CRATE_LIFT_M);
        let mut which: [Option<&[Stroke]>; 2] = [None, None];
        which[side.index()] = Some(&strokes);
        let home = [Side::Left, Side::Right].map(|s| Some(crate_home(s, nominal)));
        let (rec, res) = teach(model, &session, t, home, which, |s| {
            Ok(place_free_body(s, CRATE_BODY.1, c)?)
        })?;
        out.series(&format!("demo_{}", side.name()), &res.log);
        let d = rec
            .arm(side)
            .cloned()
            .ok_or(TaskError::MissingArm { side })?;
        out.recording(&format!("demo_{}", side.name()), &rec);
        demos.push(d);
    }
    let right = demos.remove(0);
    let left = demos.remove(0);
    let mut policy = [left, right];

    // Executed together, uncorrected.
    let before = run_crate(model, &session, &policy, Teacher::idle(), c)?;
    let task_target = c + Vector3::new(CRATE_PLACE_X - CRATE_PICK_X, 0.0, 0.0);
    let uncorrected_err = (before.seen.object_end - task_target).norm();
    let gap_before = reach_gap(&before.seen);
    let mut rounds = 0usize;

    // Synchronisation rounds, until every phase is completed within the tolerance.
    let mut last = before;
    let mut sync_rounds = 0;
    while sync_rounds < p.max_sync_rounds {
        if worst_gap(&last.seen).is_some_and(|g| g < p.sync_tolerance_s) {
            break;
        }
        let mut t = Teacher::new(hand, Vec::new(), &mut rng);
        match sync_guide(&last.result, &last.seen) {
            Some(a) => t.push(a),
            None => break,
        }
        let corr = run_crate(model, &session, &policy, t, c)?;
        rounds += 1;
        sync_rounds += 1;
        policy = both(&corr.result.recording)?;
        out.recording(&format!("correction_{rounds}_sync"), &corr.result.recording);
        last = run_crate(model, &session, &policy, Teacher::idle(), c)?;
    }

    // Pressing rounds: the teacher pushes both plates inwards while they hold the crate.
    let mut reference = last.seen.object_end;
    let mut press_rounds = 0;
    while press_rounds < p.max_press_rounds {
        let firm = press_rounds > 0
            && last.seen.max_slip_m < p.firm_slip_m
            && (last.seen.object_end - reference).norm() < size.success_radius_m;
        if firm {
            break;
        }
        let mut t = Teacher::new(hand, Vec::new(), &mut rng);
        for (i, side) in Side::BOTH.iter().enumerate() {
            if let (Some(a), Some(b)) = (last.seen.reach_s()[i], last.seen.leave_s()[i]) {
                t.push(Action {
                    arm: i,
                    start_s: (a - 0.3).max(0.0),
                    end_s: (b - 0.3).max(a),
                    kind: ActionKind::Push {
                        offset: Vector3::new(0.0, -side.y_sign() * p.press_offset_m, 0.0),
                        ramp_s: 0.3,
                    },
                });
            }
        }
        let corr = run_crate(model, &session, &policy, t, c)?;
        rounds += 1;
        press_rounds += 1;
        reference = corr.seen.object_end;
        policy = both(&corr.result.recording)?;
        out.recording(
            &format!("correction_{rounds}_press"),
            &corr.result.recording,
        );
        last = run_crate(model, &session, &policy, Teacher::idle(), c)?;
    }
    let gap_after = reach_gap(&last.seen);

    // Executions of the final policy, the crate put back by hand each time.
    CrateExecutions {
        study: "crate_async",
        model,
        params: &session,
        policy: &policy,
        nominal,
        jitter_m: config.scene.start_jitter_m,
        reference,
        radius_m: size.success_radius_m,
    }
    .run(&mut out, size)?;
    out.trial = TrialRecord {
        trial,
        object_dx_m: offset.x,
        object_dy_m: offset.y,
        correction_rounds: rounds,
        sync_rounds: Some(sync_rounds),
        press_rounds: Some(press_rounds),
        uncorrected_error_m: Some(uncorrected_err),
        uncorrected_success: Some(uncorrected_err < size.success_radius_m),
        reach_gap_before_s: gap_before,
        reach_gap_after_s: gap_after,
        reference: reference.into(),
        ..TrialRecord::default()
    };
    Ok(out)
}

/// The study's one-line description (its binary's `--help`).
pub const ABOUT: &str = "Asynchronous crate picking (paper §V-A, Fig. 7): right arm alone (slower), left arm alone, the failing uncorrected execution, synchronisation and pressing rounds, then executions.";

/// How the study is presented.
const PRESENTATION: Presentation = Presentation {
    name: "crate_async",
    figure_title: "asynchronous crate picking (Fig. 7)",
    // Fig. 7: the synchronised execution against the separate demonstrations.
    figure_solid: "execution_0",
    paper_ref: "§V-A, Fig. 7",
    paper_error_m: PAPER_ERROR_M,
};

/// The study: one unit per trial.
pub struct CrateAsync;

impl Study for CrateAsync {
    type Config = AsyncConfig;
    /// The crate scene.
    type Context = Model;
    type Fragment = TrialOutcome;

    fn name(&self) -> &'static str {
        PRESENTATION.name
    }

    fn config(&self, plan: &Plan) -> Self::Config {
        TrialConfig::of_plan(plan)
    }

    fn units(&self, config: &Self::Config) -> Vec<String> {
        super::trial_units(&config.protocol)
    }

    fn unit_cost(&self) -> u32 {
        10_000
    }

    fn prepare(&self, config: &Self::Config) -> Result<Model, StudyError> {
        super::compile(config.scene.low())
    }

    fn run_unit(
        &self,
        model: &Model,
        config: &Self::Config,
        index: usize,
    ) -> Result<TrialOutcome, StudyError> {
        Ok(run_trial(model, config, index)?)
    }

    fn finish(
        &self,
        config: &Self::Config,
        outcomes: Vec<TrialOutcome>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        super::finish_trials(&PRESENTATION, config, outcomes, dir, |outcomes| {
            let failed = outcomes
                .iter()
                .filter(|o| o.trial.uncorrected_success == Some(false))
                .count();
            let gap = |f: fn(&TrialRecord) -> Option<f64>| {
                outcomes
                    .iter()
                    .filter_map(|o| f(&o.trial))
                    .map(f64::abs)
                    .fold(0.0f64, f64::max)
            };
            format!(
                "; uncorrected execution failed in {failed} of {} trials; plates reach the crate \
                 up to {:.2} s apart before the corrections, {:.3} s after",
                outcomes.len(),
                gap(|t| t.reach_gap_before_s),
                gap(|t| t.reach_gap_after_s)
            )
        })
    }

    fn runs(
        &self,
        _config: &AsyncConfig,
        outcomes: &[TrialOutcome],
    ) -> Vec<crate::experiment::RunRow> {
        super::trial_runs(PRESENTATION.name, outcomes)
    }

    fn headline(&self) -> &'static [&'static str] {
        super::TRIAL_HEADLINE
    }

    fn seed_key(&self) -> Option<&'static str> {
        Some("protocol.seed")
    }
}
