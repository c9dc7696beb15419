//! Executions judged as a person judges them, and correction rounds that happen because one
//! failed: the current policy runs on its own; if the teacher sees it fail, they correct it in
//! the next run (their behaviours chosen from what failed), and that run's recording of both
//! arms becomes the policy; until an execution succeeds or the round cap is reached (a failed
//! trial). The first, uncorrected execution is the study's negative control. Trial 0 keeps it
//! and the first correction round for replay ([`Replays`]).

use nalgebra::Vector3;

use super::error::TaskError;
use super::outcome::{RunKind, TrialOutcome, TrialRecord};
use super::teaching::both;
use crate::execution::{Flow, Session, SessionParams, SessionResult};
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::robot::Side;
use crate::teacher::{failure_names, Correction, Criteria, TaskJudge, Teacher, Verdict};

/// One run of a policy, judged.
pub struct Attempt {
    /// The session's result.
    pub result: SessionResult,
    /// The person's judgement.
    pub verdict: Verdict,
}

/// Where the experimenter puts the object before a run: position (world, m) and yaw (rad).
pub type Placement = (Vector3<f64>, f64);

/// Which run of the correction rounds a start is asked for ([`correct_until_success`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunAt {
    /// The first, uncorrected execution.
    Uncorrected,
    /// A correction round: the person corrects the execution they last saw fail.
    Correction,
    /// The execution that checks a correction.
    Check,
}

/// Where the experimenter puts the object for each run of the rounds: the uncorrected
/// execution where it was taught; each check of a correction at a fresh put-down, within the
/// same ± `jitter_m` of the nominal spot as the executions' (the person puts it back by hand
/// before the check, as before each execution, so that the check sees what the executions
/// will); a correction round where the last check left it (the person corrects the execution
/// they saw fail, where they saw it). Its own random stream, so that nothing else drawn in the
/// trial moves.
pub struct PutDowns {
    taught: Vector3<f64>,
    nominal: Vector3<f64>,
    jitter_m: f64,
    rng: crate::rng::Rng,
    at: Vector3<f64>,
}

impl PutDowns {
    /// The put-downs of `study`'s `trial` at `seed`: taught at `taught`, the checks within
    /// ± `jitter_m` of `nominal` on x and y.
    pub fn new(
        (study, seed, trial): (&str, u64, usize),
        nominal: Vector3<f64>,
        taught: Vector3<f64>,
        jitter_m: f64,
    ) -> PutDowns {
        PutDowns {
            taught,
            nominal,
            jitter_m,
            rng: crate::rng::Rng::for_unit(seed, &format!("{study}/check_put_down"), trial as u64),
            at: taught,
        }
    }

    /// Where the object stands for `run`.
    pub fn start(&mut self, run: RunAt) -> Vector3<f64> {
        match run {
            RunAt::Uncorrected => self.at = self.taught,
            RunAt::Correction => {}
            RunAt::Check => {
                self.at = self.nominal + super::objects::jitter(&mut self.rng, self.jitter_m)
            }
        }
        self.at
    }
}

/// How long the robot must stand still, with nobody's hand on it, for a person to call the run
/// over, s.
pub const REST_S: f64 = 3.0;

/// Runs `policy` (left, right) in `model` with the object put at `placement`, the teacher's
/// `corrections` acting on what they see, judged by `criteria`. The run ends when both policies
/// have finished, at the session's time limit, or when the person sees the robot stand still
/// for [`REST_S`] with their hands off it (a stalled execution).
pub fn attempt(
    model: &Model,
    params: &SessionParams,
    policy: &[ArmDemo; 2],
    teacher: Teacher,
    mut corrections: Vec<Box<dyn Correction>>,
    placement: Placement,
    criteria: Criteria,
) -> Result<Attempt, TaskError> {
    let [l, r] = policy.clone();
    // A teacher who is a person sees through their eyes, and their corrections decide with
    // what that person tells apart; without one, every cycle as the scene is.
    let mut teacher = teacher;
    let mut eyes = teacher.take_eyes();
    if let Some(e) = &eyes {
        for c in &mut corrections {
            c.fit(e.person());
        }
    }
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![Some(l), Some(r)],
        teacher,
        params.clone(),
    )?;
    session.place_object(placement.0, placement.1)?;
    let mut judge = TaskJudge::new(criteria, 2);
    let mut rest_since: Option<f64> = None;
    let result = session.run_with(|obs, teacher, _| {
        judge.observe(obs);
        let seen = match eyes.as_mut() {
            Some(e) => e.look(obs),
            None => Some(obs),
        };
        if let Some(seen) = seen {
            for c in &mut corrections {
                c.step(seen, teacher);
            }
        }
        let t = obs.t_s;
        rest_since = if obs.hands_at_rest(0.005) && teacher.end() <= t {
            Some(rest_since.unwrap_or(t))
        } else {
            None
        };
        if rest_since.is_some_and(|s| t - s >= REST_S) {
            Flow::Stop
        } else {
            Flow::Default
        }
    })?;
    Ok(Attempt {
        result,
        verdict: judge.verdict(),
    })
}

/// What the correction rounds of a trial gave.
pub struct Rounds {
    /// The final policy, left and right.
    pub policy: [ArmDemo; 2],
    /// The negative control: the first, uncorrected execution.
    pub control: Verdict,
    /// Per round: the failures that caused it, the behaviours the teacher used, and what
    /// failed in the correction run itself.
    pub rounds: Vec<(String, String, String)>,
    /// The last correction round's judgement (None: no round).
    pub reference: Option<Verdict>,
    /// The last check execution's judgement.
    pub last: Verdict,
    /// Whether the cap was reached with the policy still failing (or the teacher had no
    /// correction for what failed).
    pub capped: bool,
}

impl Rounds {
    /// The rounds' behaviours, `;` between rounds.
    pub fn kinds(&self) -> String {
        self.joined(|(_, k, _)| k)
    }

    /// What failed before each round, `;` between rounds.
    pub fn triggers(&self) -> String {
        self.joined(|(f, _, _)| f)
    }

    /// What failed in each correction run itself, `;` between rounds.
    pub fn during(&self) -> String {
        self.joined(|(_, _, d)| d)
    }

    fn joined(&self, field: fn(&(String, String, String)) -> &String) -> String {
        let parts: Vec<&str> = self.rounds.iter().map(|r| field(r).as_str()).collect();
        parts.join(";")
    }
}

/// What trial 0 keeps of the rounds for replay: the uncorrected execution (`uncorrected`) and
/// the first correction round (`correction_1_<behaviours>`), both run in the scene named
/// `scene` (a `SceneParams` name of the study's configured scenes).
#[derive(Debug, Clone, Copy)]
pub struct Replays<'a> {
    /// The scene the rounds run in.
    pub scene: &'a str,
    /// What the uncorrected execution shows, for the video's overlay.
    pub uncorrected: &'a str,
}

/// Runs the correction rounds from `policy`. `run` runs a policy with a teacher and their
/// behaviours (idle and none: an autonomous execution), told which run of the rounds it is
/// (where the object stands may depend on it: [`PutDowns`]); `teacher` makes the person of a
/// correction round; `choose` is what they do about the last execution's failures (nothing:
/// they have no correction for them, and the trial is capped). At most `max_rounds` rounds. The recordings of the rounds go
/// into `out` (`correction_K_<behaviours>`), the first round's log into its series, and in
/// trial 0 the uncorrected execution and the first round into its replays (`replays`).
pub fn correct_until_success(
    max_rounds: usize,
    mut policy: [ArmDemo; 2],
    out: &mut TrialOutcome,
    replays: Replays<'_>,
    mut run: impl FnMut(
        &[ArmDemo; 2],
        Teacher,
        Vec<Box<dyn Correction>>,
        RunAt,
    ) -> Result<Attempt, TaskError>,
    mut teacher: impl FnMut() -> Teacher,
    mut choose: impl FnMut(&Verdict) -> Vec<Box<dyn Correction>>,
) -> Result<Rounds, TaskError> {
    let first = run(&policy, Teacher::idle(), Vec::new(), RunAt::Uncorrected)?;
    out.series("uncorrected", &first.result.log);
    out.safety("uncorrected", &first.result);
    let attempt = RunKind::Attempt;
    out.keep(
        "uncorrected",
        attempt,
        replays.scene,
        &first.result,
        Some(&first.verdict),
    );
    out.replay(
        "uncorrected",
        replays.uncorrected,
        replays.scene,
        &first.result,
    );
    let control = first.verdict;
    let mut last = control.clone();
    let mut rounds = Vec::new();
    let mut reference = None;
    let mut gave_up = false;
    while !last.success() && rounds.len() < max_rounds {
        let behaviours = choose(&last);
        if behaviours.is_empty() {
            gave_up = true;
            break;
        }
        let kinds = behaviours
            .iter()
            .map(|b| b.name())
            .collect::<Vec<_>>()
            .join("+");
        let corr = run(&policy, teacher(), behaviours, RunAt::Correction)?;
        let k = rounds.len() + 1;
        policy = both(&corr.result.recording)?;
        out.safety(&format!("correction_{k}"), &corr.result);
        out.recording(&format!("correction_{k}_{kinds}"), &corr.result.recording);
        let (name, verdict) = (format!("correction_{k}_{kinds}"), Some(&corr.verdict));
        out.keep(
            &name,
            RunKind::Correction,
            replays.scene,
            &corr.result,
            verdict,
        );
        if k == 1 {
            out.series("correction_1", &corr.result.log);
            out.replay(
                &format!("correction_1_{kinds}"),
                &format!(
                    "correction 1: {}",
                    kinds.replace('+', " + ").replace('_', " ")
                ),
                replays.scene,
                &corr.result,
            );
        }
        rounds.push((
            failure_names(&last.failures),
            kinds,
            failure_names(&corr.verdict.failures),
        ));
        reference = Some(corr.verdict);
        let after = run(&policy, Teacher::idle(), Vec::new(), RunAt::Check)?;
        out.safety(&format!("after_correction_{k}"), &after.result);
        let (name, verdict) = (format!("after_correction_{k}"), Some(&after.verdict));
        out.keep(&name, attempt, replays.scene, &after.result, verdict);
        last = after.verdict;
    }
    Ok(Rounds {
        policy,
        control,
        rounds,
        reference,
        capped: gave_up || !last.success(),
        last,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The uncorrected run is where the object was taught; each check is a new put-down
    /// within ± the jitter of the nominal spot, and a correction round is where the last check
    /// left it (the execution the person saw fail).
    #[test]
    fn checks_are_put_down_anew_and_corrections_stay_where_the_check_failed() {
        let nominal = Vector3::new(0.5, 0.0, 0.1);
        let taught = nominal + Vector3::new(0.004, -0.003, 0.0);
        let mut p = PutDowns::new(("crate_sync", 3, 1), nominal, taught, 0.03);
        assert_eq!(p.start(RunAt::Uncorrected), taught);
        assert_eq!(p.start(RunAt::Correction), taught);
        let mut checks = Vec::new();
        for _ in 0..20 {
            let c = p.start(RunAt::Check);
            assert_eq!(p.start(RunAt::Correction), c);
            let d = c - nominal;
            assert!(
                d.x.abs() <= 0.03 && d.y.abs() <= 0.03 && d.z == 0.0,
                "{d:?}"
            );
            checks.push(c);
        }
        // Twenty uniform draws over ± 3 cm: they differ from one another and spread over
        // more than half the range on each axis (a stuck or zero draw would not).
        let spread = |f: fn(&Vector3<f64>) -> f64| {
            let v: Vec<f64> = checks.iter().map(f).collect();
            v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
        };
        assert!(spread(|c| c.x) > 0.03 && spread(|c| c.y) > 0.03);
        // The same trial draws the same put-downs; another trial others.
        let mut again = PutDowns::new(("crate_sync", 3, 1), nominal, taught, 0.03);
        assert_eq!(again.start(RunAt::Check), checks[0]);
        let mut other = PutDowns::new(("crate_sync", 3, 2), nominal, taught, 0.03);
        assert_ne!(other.start(RunAt::Check), checks[0]);
    }
}
