//! Asynchronous crate picking (paper §V-A, Fig. 7): the teacher demonstrates the pick and
//! place with the right arm alone (slower), then with the left arm alone; executed together
//! the arms do not reach the crate at the same time and cannot hold it (the negative control).
//! Correction rounds follow only when an execution fails as a person judges it, one concern at
//! a time in the order the paper's person fixed them (`task.one_concern_per_round`): first the
//! timing, when the plates were out of step: the teacher keeps the plates in step through the
//! whole motion, holding the plate that arrives first and then whichever plate runs ahead
//! through the lift, the carry and the set-down ([`KeepInStep`]; §V-A: the held arm
//! "virtually stops"); then, "given the perfect obtained synchronization", the grip, when the
//! crate was not lifted, slipped, dropped or tilted: they press the plates onto the crate while
//! it is carried ([`PressInward`], never let go while it is in the air). Each correction's
//! recording of both arms replaces the policy (as the authors' system); rounds repeat until an
//! execution succeeds, up to the protocol's cap.

use nalgebra::Vector3;

use super::crate_task::{
    crate_criteria, crate_target, plate_facing, run_crate, CrateExecutions, CRATE_BODY,
    CRATE_LIFT_M,
};
use super::objects::{jitter, place_free_body};
use super::outcome::RunKind;
use super::outcome::{TrialOutcome, TrialRecord};
use super::rounds::{correct_until_success, PutDowns, Replays};
use super::scaffold::DualArmTask;
use super::teaching::{teach, teacher, Pose, Stroke};
use super::{CrateScene, Presentation, TaskError, TrialConfig};
use crate::experiment::study::{Plan, StudyError};
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::SceneParams;
use crate::teacher::{
    Correction, Failure, HoldEarlyArm, KeepInStep, PressInward, Verdict, Waypoint,
};

/// The study's own parameters (the `task` section of its configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AsyncTask {
    /// The right arm's demonstration speed relative to the left arm's (paper §V-A: it is
    /// slower; 0.7, our choice).
    pub right_speed_scale: f64,
    /// In step: the plates arrive at the crate within this time of each other, s (0.5: what
    /// a person sees as out of step; our choice).
    pub sync_tolerance_s: f64,
    /// The teacher decides to grip the plate that arrives first when they see it this far
    /// from the crate's face, m: a range [lo, hi] each trial's person chooses from,
    /// uniformly (lo = hi: every person the same). Default 5–12 cm, our choice: a person who
    /// means to stop the early plate on its way decides before it is close, since their grip
    /// comes their reaction time and up to one look later (0.4–0.7 s, 6–10 cm of the
    /// plate's approach at the hand's 0.15 m/s); 12 cm is where the demonstrated approach
    /// starts its descent beside the crate. With the ideal observer, who grips at once, 8 cm
    /// was measured to work and 3 or 5 cm to leave the released plate about 1 cm off the
    /// face (a held arm's attractor runs up to λ_x ahead along its path, issue 22).
    pub hold_near_m: [f64; 2],
    /// After a synchronisation round whose check was still out of step, the person grips
    /// this much earlier in the next (they saw the grip come too late), m, up to
    /// [`HOLD_NEAR_MAX_M`] (our choice; 0: they keep their first choice). A configuration
    /// without this key gets 0.03.
    #[serde(default = "default_hold_earlier")]
    pub hold_earlier_m: f64,
    /// The teacher decides to press once they see both plates this close to the crate's
    /// faces, m: a range [lo, hi] each trial's person chooses from (default 3–8 cm, our
    /// choice: from at the faces to where the demonstrated approach reaches the crate's
    /// height; the press must be on before the arms lift, and it comes a reaction time and
    /// up to a look after the decision). A configuration without this key gets the default.
    #[serde(default = "default_press_near")]
    pub press_near_m: [f64; 2],
    /// After a press round whose check still failed the grip or the timing, the person
    /// presses this much earlier in the next, m, up to [`PRESS_NEAR_MAX_M`] (our choice; 0:
    /// they keep their first choice). A configuration without this key gets 0.02.
    #[serde(default = "default_press_earlier")]
    pub press_earlier_m: f64,
    /// The teacher presses each plate onto the crate with this force, N (below the hand's
    /// limit; our choice).
    pub press_force_n: f64,
    /// Where the plates stop in the single-arm demonstrations: this far outside the faces, m
    /// (a person touches the crate lightly with one plate; one plate cannot squeeze it).
    pub touch_gap_m: f64,
    /// One concern per round, timing before grip (true: as the paper's person, who
    /// synchronised first and pressed in the next round, §V-A); false: every behaviour the
    /// last failures call for in the same round (the ablation's "protocol order" off). A
    /// configuration without this key (from before it) gets false, as it ran.
    #[serde(default)]
    pub one_concern_per_round: bool,
    /// The synchronisation keeps the plates in step through the whole motion (true:
    /// [`KeepInStep`]); false: only on the way to the crate and while both plates touch it
    /// ([`HoldEarlyArm`], the ablation's "whole-motion sync" off). A configuration without
    /// this key gets false, as it ran.
    #[serde(default)]
    pub sync_whole_motion: bool,
}

fn default_press_near() -> [f64; 2] {
    [0.03, 0.08]
}

fn default_press_earlier() -> f64 {
    0.02
}

/// The earliest a person starts pressing, m from the crate's faces (where the demonstrated
/// approach reaches the crate's height: 8 cm off the faces).
pub const PRESS_NEAR_MAX_M: f64 = 0.08;

/// A person's moments for the corrections of crate_async: where they see the plates when
/// they decide to grip the early one, and to press, m from the crate's faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// Grip the early plate at this distance, m.
    pub hold_near_m: f64,
    /// Press once both are this close, m.
    pub press_near_m: f64,
    /// Both concerns in one round: set once a press round put the plates out of step (one
    /// concern at a time would then go round in circles).
    pub together: bool,
}

fn default_hold_earlier() -> f64 {
    0.03
}

/// The earliest a person grips the early plate, m from the crate's face (where the
/// demonstrated approach starts its descent beside the crate: 12 cm off the face).
pub const HOLD_NEAR_MAX_M: f64 = 0.12;

impl Default for AsyncTask {
    fn default() -> AsyncTask {
        AsyncTask {
            right_speed_scale: 0.7,
            sync_tolerance_s: 0.5,
            hold_near_m: [0.05, 0.12],
            hold_earlier_m: default_hold_earlier(),
            press_near_m: default_press_near(),
            press_earlier_m: default_press_earlier(),
            press_force_n: 40.0,
            touch_gap_m: 0.003,
            one_concern_per_round: true,
            sync_whole_motion: true,
        }
    }
}

/// The study's complete configuration.
pub type AsyncConfig = TrialConfig<AsyncTask, CrateScene>;

/// The paper's result (§V-A): final crate position error over 25 executions, m.
pub const PAPER_ERROR_M: (f64, f64) = (0.021, 0.009);

/// The teacher's pick-and-place path for the plate on `side` around a crate centred at `c`:
/// above and beside the crate, beside it, against its face (`squeeze` m inside it; negative:
/// outside), lift, carry to `place` (x and y of the crate's intended centre), lower, open and go
/// to a rest pose.
pub fn crate_strokes(
    side: Side,
    c: Vector3<f64>,
    width: f64,
    squeeze: f64,
    lift: f64,
    place: Vector3<f64>,
) -> Vec<Stroke> {
    let sy = side.y_sign();
    let half = width / 2.0;
    let rot = Some(plate_facing(side));
    let at = |x: f64, y0: f64, gap: f64, z: f64| {
        Stroke::Move(Waypoint {
            pos: Vector3::new(x, y0 + sy * (half + gap), z),
            rot,
        })
    };
    let (px, py) = (place.x, place.y);
    vec![
        at(c.x, c.y, 0.12, c.z + lift),
        at(c.x, c.y, 0.08, c.z),
        at(c.x, c.y, -squeeze, c.z),
        Stroke::Dwell(0.6),
        at(c.x, c.y, -squeeze, c.z + lift),
        at(px, py, -squeeze, c.z + lift),
        at(px, py, -squeeze, c.z + 0.003),
        Stroke::Dwell(0.6),
        at(px, py, 0.10, c.z),
        at(px + 0.10, py, 0.20, c.z + 0.25),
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

/// The nominal crate centre of a scene, world frame.
pub fn crate_center(model: &Model) -> Result<Vector3<f64>, TaskError> {
    let body = model.body(CRATE_BODY.0)?;
    Ok(Vector3::from(model.body_pos(body)))
}

/// Whether a verdict shows a grasp problem a press would fix: the crate not lifted, dropped,
/// slid down between the plates or turned in them.
pub fn grasp_failed(v: &crate::teacher::Verdict) -> bool {
    v.failed(Failure::NotLifted)
        || v.failed(Failure::Dropped)
        || v.failed(Failure::Slipped)
        || v.failed(Failure::Tilted)
}

/// What the teacher does about the last execution's failures (nothing: they have no
/// correction for them): keep the plates in step if they were out of step, press the plates
/// on if the grip failed; with `one_concern_per_round`, the timing alone first.
pub fn async_corrections(p: &AsyncTask, at: Moments, last: &Verdict) -> Vec<Box<dyn Correction>> {
    let mut behaviours: Vec<Box<dyn Correction>> = Vec::new();
    let timing = last.failed(Failure::OutOfStep);
    if timing || (at.together && !last.success()) {
        if p.sync_whole_motion {
            behaviours.push(Box::new(KeepInStep::new(at.hold_near_m)));
        } else {
            let mut hold = HoldEarlyArm::default();
            hold.near_m = at.hold_near_m;
            behaviours.push(Box::new(hold));
        }
    }
    let press = grasp_failed(last) && !(timing && p.one_concern_per_round);
    // Once the concerns went round in circles, both, whatever failed.
    let press = press || (at.together && !last.success());
    if press {
        // Once both plates are beside the crate, the person presses them onto it.
        behaviours.push(Box::new(PressInward::beside(
            p.press_force_n,
            at.press_near_m,
        )));
    }
    behaviours
}

/// One trial: teaching, the uncorrected execution, correction rounds while executions fail,
/// and `size.executions` executions.
pub fn run_trial(
    model: &Model,
    config: &AsyncConfig,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    let (p, size) = (&config.task, &config.protocol);
    let session = config.session(CRATE_BODY.0);
    let taught = config.correction_session(CRATE_BODY.0);
    let hand = config.teacher;
    let mut rng = Rng::for_unit(size.seed, "crate_async", trial as u64);
    let (person, mut choices) = config.person("crate_async", trial);
    let first = Moments {
        hold_near_m: choices.uniform_in(p.hold_near_m[0], p.hold_near_m[1]),
        press_near_m: choices.uniform_in(p.press_near_m[0], p.press_near_m[1]),
        together: false,
    };
    let (mut at, mut last_round) = (first, (false, false));
    let person = person.as_ref();
    let nominal = crate_center(model)?;
    let offset = jitter(&mut rng, config.scene.start_jitter_m);
    let c = nominal + offset;
    let crate_size = config.scene.crate_box.size;
    let target = crate_target(crate_size[2]);
    let criteria = crate_criteria(target, size, p.sync_tolerance_s);
    let mut out = TrialOutcome::new(trial);
    out.keep_all_runs = size.keep_every_run;
    let scene = config.scene.low().name;

    // Teaching: the right arm alone (slower), then the left arm alone.
    let mut demos: Vec<ArmDemo> = Vec::new();
    for side in [Side::Right, Side::Left] {
        let scale = if side == Side::Right {
            p.right_speed_scale
        } else {
            1.0
        };
        let t = teacher(&mut rng, hand, scale, person);
        let strokes = crate_strokes(side, c, crate_size[1], -p.touch_gap_m, CRATE_LIFT_M, target);
        let mut which: [Option<&[Stroke]>; 2] = [None, None];
        which[side.index()] = Some(&strokes);
        let home = [Side::Left, Side::Right].map(|s| Some(crate_home(s, nominal)));
        let (rec, res) = teach(model, &taught, t, home, which, |s| {
            Ok(place_free_body(s, CRATE_BODY.1, c)?)
        })?;
        out.series(&format!("demo_{}", side.name()), &res.log);
        out.safety(&format!("demo_{}", side.name()), &res);
        let name = format!("demo_{}", side.name());
        out.keep(&name, RunKind::Demonstration, &scene, &res, None);
        let d = rec
            .arm(side)
            .cloned()
            .ok_or(TaskError::MissingArm { side })?;
        out.recording(&format!("demo_{}", side.name()), &rec);
        demos.push(d);
    }
    let right = demos.remove(0);
    let left = demos.remove(0);

    // Executed together: the negative control; then a correction round per failed execution.
    let mut put_downs = PutDowns::new(
        ("crate_async", size.seed, trial),
        nominal,
        c,
        config.scene.start_jitter_m,
    );
    let rounds = correct_until_success(
        size.max_rounds,
        [left, right],
        &mut out,
        Replays {
            scene: &scene,
            uncorrected: "uncorrected, the arms taught separately",
        },
        |pol, t, behaviours, run| {
            let params = if behaviours.is_empty() {
                &session
            } else {
                &taught
            };
            let start = put_downs.start(run);
            run_crate(model, params, pol, (t, behaviours), start, criteria)
        },
        || teacher(&mut rng, hand, 1.0, person),
        |last| {
            // A person who saw their last correction not take acts earlier the next time:
            // the grip if the plates were still out of step, the press if the grip still
            // failed or the press put them out of step.
            let (synced, pressed) = last_round;
            if synced && last.failed(Failure::OutOfStep) {
                let max = HOLD_NEAR_MAX_M.max(at.hold_near_m);
                at.hold_near_m = (at.hold_near_m + p.hold_earlier_m).min(max);
            }
            if pressed && (grasp_failed(last) || last.failed(Failure::OutOfStep)) {
                let max = PRESS_NEAR_MAX_M.max(at.press_near_m);
                at.press_near_m = (at.press_near_m + p.press_earlier_m).min(max);
            }
            // A press that put the plates out of step: from now on both in one round.
            at.together |= pressed && !synced && last.failed(Failure::OutOfStep);
            let b = async_corrections(p, at, last);
            last_round = (
                b.iter().any(|c| c.name() != "press_inward"),
                b.iter().any(|c| c.name() == "press_inward"),
            );
            b
        },
    )?;
    let reference = rounds
        .reference
        .as_ref()
        .unwrap_or(&rounds.control)
        .final_pos;

    // Executions of the final policy, the crate put back by hand each time.
    CrateExecutions {
        study: "crate_async",
        model,
        params: &session,
        policy: &rounds.policy,
        nominal,
        jitter_m: config.scene.start_jitter_m,
        criteria,
        reference,
        scene: &scene,
    }
    .run(&mut out, size)?;
    out.trial = TrialRecord::of_rounds(trial, offset, &rounds);
    out.person = person.copied();
    out.hold_near_m = Some(first.hold_near_m);
    out.press_near_m = Some(first.press_near_m);
    Ok(out)
}

/// The study's one-line description (its binary's `--help`).
pub const ABOUT: &str = "Asynchronous crate picking (paper §V-A, Fig. 7): right arm alone (slower), left arm alone, the uncorrected execution (the negative control), correction rounds while executions fail (one concern at a time: keep the plates in step, then press them on), then coupled executions.";

/// How the study is presented.
const PRESENTATION: Presentation = Presentation {
    name: "crate_async",
    figure_title: "asynchronous crate picking (Fig. 7)",
    // Fig. 7: the synchronised execution against the separate demonstrations.
    figure_solid: "execution_0",
    paper_ref: "§V-A, Fig. 7",
    paper_error_m: PAPER_ERROR_M,
    paper_note: "always placed correctly after the corrections; one synchronisation and one pressing round per trial, one trial needed one extra round and two trials two (§V-A)",
    // §V-A: 1 sync + 1 press in every trial; one trial one extra round, two trials two.
    paper_rounds: &[(2, 2), (3, 1), (4, 2)],
};

/// The study: one unit per trial.
pub struct CrateAsync;

impl DualArmTask for CrateAsync {
    type Task = AsyncTask;
    type Scene = CrateScene;
    /// The crate scene.
    type Context = Model;

    fn presentation(&self) -> &'static Presentation {
        &PRESENTATION
    }

    fn config(&self, plan: &Plan) -> AsyncConfig {
        TrialConfig::of_plan(plan)
    }

    fn scenes(&self, config: &AsyncConfig) -> Vec<SceneParams> {
        vec![config.scene.low()]
    }

    fn prepare(&self, config: &AsyncConfig) -> Result<Model, StudyError> {
        let model = super::compile(config.scene.low())?;
        config.video.check_camera(&model)?;
        Ok(model)
    }

    fn run_trial(
        &self,
        model: &Model,
        config: &AsyncConfig,
        trial: usize,
    ) -> Result<TrialOutcome, TaskError> {
        run_trial(model, config, trial)
    }

    fn finding(&self, outcomes: &[TrialOutcome]) -> String {
        let gap = |f: fn(&TrialRecord) -> Option<f64>| {
            outcomes
                .iter()
                .map(|o| f(&o.trial).map_or(f64::INFINITY, f64::abs))
                .fold(0.0f64, f64::max)
        };
        format!(
            "; plates arrive up to {:.2} s apart uncorrected, {:.2} s after the corrections",
            gap(|t| t.control_arrival_gap_s),
            gap(|t| t.arrival_gap_after_s)
        )
    }
}
