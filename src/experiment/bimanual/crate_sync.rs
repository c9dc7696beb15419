//! Synchronous crate picking (paper §V-B, Fig. 8): one bimanual demonstration (the teacher
//! moves both plates at once and squeezes the crate) on the table, executed with the arms
//! coupled (eq. 16–17). Then the crate stands higher, on a support: the original policy runs
//! there first (the negative control: its plates arrive low on the crate). When an execution
//! fails and the teacher saw the plates arrive well below the crate's centre, they keep both
//! hands up at the centre's height while the arms approach, until the crate is off the support
//! ([`KeepAbove`]); when the grasp failed, they also press the plates on ([`PressInward`]). The
//! recording replaces the policy, which afterwards follows the original motion: lift, carry,
//! place on the table. Rounds repeat while executions fail, up to the protocol's cap.

use super::crate_async::{self, grasp_failed};
use super::crate_task::{crate_criteria, crate_target, run_crate, CrateExecutions, CRATE_BODY};
use super::objects::{jitter, place_free_body};
use super::outcome::RunKind;
use super::outcome::{TrialOutcome, TrialRecord};
use super::rounds::{correct_until_success, PutDowns, Replays};
use super::scaffold::DualArmTask;
use super::teaching::{teach, teacher, Stroke};
use super::{CrateScene, Presentation, TaskError, TrialConfig};
use crate::experiment::study::{Plan, StudyError};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::SceneParams;
use crate::teacher::{
    AlignWithObject, Correction, Criteria, Failure, KeepAbove, KeepInStep, PressInward, Teacher,
};

/// The study's own parameters (the `task` section of its configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncTask {
    /// In the bimanual demonstration the hands aim this far inside the crate's faces, m: each
    /// squeezes with the hand's force limit, which the foam records as a squeeze.
    pub demo_squeeze_m: f64,
    /// How high the demonstration lifts the crate, m (0.30, our choice: above the centre of
    /// the crate on its support, so that a reshaped grasp there joins the original lift).
    pub demo_lift_m: f64,
    /// The teacher keeps the hands up when they arrived more than this below the crate's
    /// centre, m (our choice).
    pub low_arrival_m: f64,
    /// The teacher presses each plate onto the crate with this force, N (when the grasp
    /// failed).
    pub press_force_n: f64,
    /// ... once both plates are this close to the crate's faces, level with its centre, m
    /// (a configuration without this key, from before it, gets 0.15, as it ran).
    #[serde(default = "default_press_near")]
    pub press_near_m: f64,
    /// Duration of each ramp in and out of the teacher's lift, s.
    pub keep_ramp_s: f64,
    /// The plates must arrive within this time of each other, s (0.5: what a person sees as
    /// out of step; our choice).
    pub sync_tolerance_s: f64,
    /// When a check is out of step, the person holds the plate that runs ahead once they see
    /// it this far from the crate's face, m: a range [lo, hi] each trial's person chooses
    /// from (crate_async's `hold_near_m`, with its reasoning; issue 32: the coupled
    /// executions are out of step only from starts they were not taught at). A configuration
    /// without this key gets [0.05, 0.12].
    #[serde(default = "default_hold_near")]
    pub hold_near_m: [f64; 2],
    /// When a check's plates met the crate off its centre along the plates by more than
    /// this, or by more than the person can tell apart if that is more, the person steers
    /// them onto its centre in the next round, m (1 cm, our choice, user_corrections' own).
    /// A configuration without this key gets 0.01.
    #[serde(default = "default_align_min")]
    pub align_min_m: f64,
}

fn default_press_near() -> f64 {
    0.15
}

fn default_hold_near() -> [f64; 2] {
    [0.05, 0.12]
}

fn default_align_min() -> f64 {
    0.01
}

impl Default for SyncTask {
    fn default() -> SyncTask {
        SyncTask {
            demo_squeeze_m: 0.05,
            demo_lift_m: 0.30,
            low_arrival_m: 0.03,
            press_force_n: 40.0,
            press_near_m: default_press_near(),
            keep_ramp_s: 0.5,
            sync_tolerance_s: 0.5,
            hold_near_m: default_hold_near(),
            align_min_m: default_align_min(),
        }
    }
}

/// The study's complete configuration.
pub type SyncConfig = TrialConfig<SyncTask, CrateScene>;

/// The study's defaults: [`TrialConfig::of_plan`]'s (coupled executions, eq. 16–17) except two,
/// which keep what this study ran with before issue 22, because with those of the other two
/// studies its reshaping round fails (measured on trial 0, seed 0, issue 22):
/// - the GGP as the paper's text (`policy.uncertainty = "paper_text"`): with the authors' code
///   an arm held off its path on the way keeps β = 1 and "virtually stops" (the property that
///   lets crate_async's person synchronise the arms), so the person who keeps the plates up at
///   the higher crate's height holds the robot still: the plates stay 10 cm off the crate and
///   the press never reaches it (0 of 2 executions, 5 rounds, all capped);
/// - the coupling also in the correction rounds (`controller.coupling_while_taught`): without
///   it the reshaped round did not lift the crate off its support even with the paper's text.
pub fn default_config(plan: &Plan) -> SyncConfig {
    let mut c = SyncConfig::of_plan(plan);
    c.policy = crate::experiment::config::PolicyConfig::with_uncertainty(
        crate::experiment::config::Uncertainty::PaperText,
    );
    c.controller.coupling_while_taught = true;
    c
}

/// The paper's result (§V-B), m.
pub const PAPER_ERROR_M: (f64, f64) = (0.005, 0.004);

/// The scenes of the experiment.
pub struct Scenes<'a> {
    /// The crate on the table (the demonstration).
    pub low: &'a Model,
    /// The crate on a support (the corrections and executions).
    pub high: &'a Model,
}

/// The compiled scenes, owned (the study's context).
pub struct OwnedScenes {
    /// The crate on the table.
    pub low: Model,
    /// The crate on its support.
    pub high: Model,
}

/// One trial: the bimanual demonstration, its execution on the table, the original policy on
/// the higher crate, correction rounds while executions there fail, and `size.executions`
/// executions there.
pub fn run_trial(
    scenes: &Scenes,
    config: &SyncConfig,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    let (p, size) = (&config.task, &config.protocol);
    let mut rng = Rng::for_unit(size.seed, "crate_sync", trial as u64);
    let (person, mut choices) = config.person("crate_sync", trial);
    let hold_near_m = choices.uniform_in(p.hold_near_m[0], p.hold_near_m[1]);
    let person = person.as_ref();
    let session = config.session(CRATE_BODY.0);
    let taught = config.correction_session(CRATE_BODY.0);
    let hand = config.teacher;
    let crate_size = config.scene.crate_box.size;
    let low = crate_async::crate_center(scenes.low)?;
    let high = crate_async::crate_center(scenes.high)?;
    let offset = jitter(&mut rng, config.scene.start_jitter_m);
    let c = low + offset;
    let target = crate_target(crate_size[2]);
    // Lifted: off the support (the crate ends lower, on the table).
    let criteria = Criteria {
        lift_min_m: 0.02,
        ..crate_criteria(target, size, p.sync_tolerance_s)
    };
    let mut out = TrialOutcome::new(trial);
    out.keep_all_runs = size.keep_every_run;
    let low_scene = config.scene.low().name;

    // One bimanual demonstration, squeezing the crate.
    let t = teacher(&mut rng, hand, 1.0, person);
    let strokes: Vec<Vec<Stroke>> = Side::BOTH
        .iter()
        .map(|&s| {
            crate_async::crate_strokes(s, c, crate_size[1], p.demo_squeeze_m, p.demo_lift_m, target)
        })
        .collect();
    let home = Side::BOTH.map(|s| Some(crate_async::crate_home(s, low)));
    let (rec, res) = teach(
        scenes.low,
        &taught,
        t,
        home,
        [Some(&strokes[0]), Some(&strokes[1])],
        |s| Ok(place_free_body(s, CRATE_BODY.1, c)?),
    )?;
    out.series("demo_both", &res.log);
    out.safety("demo_both", &res);
    out.keep("demo_both", RunKind::Demonstration, &low_scene, &res, None);
    out.recording("demo_both", &rec);
    let policy = super::teaching::both(&rec)?;

    // The demonstration executed where it was taught (the crate on the table).
    let idle = (Teacher::idle(), Vec::new());
    let check = run_crate(scenes.low, &session, &policy, idle, c, criteria)?;
    out.safety("demo_check", &check.result);
    let verdict = Some(&check.verdict);
    out.keep(
        "demo_check",
        RunKind::Attempt,
        &low_scene,
        &check.result,
        verdict,
    );

    // The higher crate: the original policy (the negative control), then corrections.
    let ch = high + offset;
    let mut put_downs = PutDowns::new(
        ("crate_sync", size.seed, trial),
        high,
        ch,
        config.scene.start_jitter_m,
    );
    let scene = config.scene.high().name;
    let rounds = correct_until_success(
        size.max_rounds,
        policy,
        &mut out,
        Replays {
            scene: &scene,
            uncorrected: "uncorrected, the crate on its support",
        },
        |pol, t, behaviours, run| {
            let params = if behaviours.is_empty() {
                &session
            } else {
                &taught
            };
            let start = put_downs.start(run);
            run_crate(scenes.high, params, pol, (t, behaviours), start, criteria)
        },
        || teacher(&mut rng, hand, 1.0, person),
        |last| {
            let mut behaviours: Vec<Box<dyn Correction>> = Vec::new();
            // Plates that arrived low (or not at all): the person brings them up to the
            // crate and presses them onto it.
            let low = last.arrival_below_m.is_none_or(|b| b > p.low_arrival_m)
                || last.arrived_s.iter().any(Option::is_none);
            if low {
                let mut keep = KeepAbove::default();
                keep.ramp_s = p.keep_ramp_s;
                behaviours.push(Box::new(keep));
            }
            if low || grasp_failed(last) {
                // Beside the crate, level with its centre.
                behaviours.push(Box::new(PressInward::beside(
                    p.press_force_n,
                    p.press_near_m,
                )));
            }
            // From a start the policy was not taught at (issue 32: the checks are put down
            // anew): plates out of step are kept in step, plates that met the crate off its
            // centre are steered onto it.
            if last.failed(Failure::OutOfStep) {
                behaviours.push(Box::new(KeepInStep::new(hold_near_m)));
            }
            let align_min = person.map_or(p.align_min_m, |q| q.tells_apart_m(p.align_min_m));
            if let Some(off) = last
                .arrival_offset_m
                .filter(|o| o[0].hypot(o[1]) > align_min)
            {
                if let Some(mut a) = AlignWithObject::along(off) {
                    a.ramp_s = p.keep_ramp_s;
                    behaviours.push(Box::new(a));
                }
            }
            behaviours
        },
    )?;
    let reference = rounds
        .reference
        .as_ref()
        .unwrap_or(&rounds.control)
        .final_pos;

    CrateExecutions {
        study: "crate_sync",
        model: scenes.high,
        params: &session,
        policy: &rounds.policy,
        nominal: high,
        jitter_m: config.scene.start_jitter_m,
        criteria,
        reference,
        scene: &scene,
    }
    .run(&mut out, size)?;
    out.trial = TrialRecord {
        demo_check_error_m: Some(check.verdict.error_m),
        ..TrialRecord::of_rounds(trial, offset, &rounds)
    };
    out.person = person.copied();
    out.hold_near_m = Some(hold_near_m);
    Ok(out)
}

/// The study's one-line description (its binary's `--help`).
pub const ABOUT: &str = "Synchronous crate picking (paper §V-B, Fig. 8): one bimanual demonstration, coupled execution, the original policy on a higher crate (the negative control), then reshaping rounds while executions there fail.";

/// How the study is presented.
const PRESENTATION: Presentation = Presentation {
    name: "crate_sync",
    figure_title: "crate reshaped for a higher crate (Fig. 8)",
    // Fig. 8: the reshaping round, with the teacher's push.
    figure_solid: "correction_1",
    paper_ref: "§V-B, Fig. 8",
    paper_error_m: PAPER_ERROR_M,
    paper_note:
        "successful; two correction rounds in the first two trials, one in the last three (§V-B)",
    paper_rounds: &[(1, 3), (2, 2)],
};

/// The study: one unit per trial.
pub struct CrateSync;

impl DualArmTask for CrateSync {
    type Task = SyncTask;
    type Scene = CrateScene;
    type Context = OwnedScenes;

    fn presentation(&self) -> &'static Presentation {
        &PRESENTATION
    }

    fn config(&self, plan: &Plan) -> SyncConfig {
        default_config(plan)
    }

    fn scenes(&self, config: &SyncConfig) -> Vec<SceneParams> {
        vec![config.scene.low(), config.scene.high()]
    }

    fn prepare(&self, config: &SyncConfig) -> Result<OwnedScenes, StudyError> {
        let scenes = OwnedScenes {
            low: super::compile(config.scene.low())?,
            high: super::compile(config.scene.high())?,
        };
        config.video.check_camera(&scenes.high)?;
        Ok(scenes)
    }

    fn run_trial(
        &self,
        scenes: &OwnedScenes,
        config: &SyncConfig,
        trial: usize,
    ) -> Result<TrialOutcome, TaskError> {
        let scenes = Scenes {
            low: &scenes.low,
            high: &scenes.high,
        };
        run_trial(&scenes, config, trial)
    }

    fn finding(&self, outcomes: &[TrialOutcome]) -> String {
        let worst = outcomes
            .iter()
            .filter_map(|o| o.trial.demo_check_error_m)
            .fold(0.0f64, f64::max);
        format!("; the demonstration on the table ends within {worst:.3} m of its target")
    }
}
