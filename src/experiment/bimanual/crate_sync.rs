//! Synchronous crate picking (paper §V-B, Fig. 8): one bimanual demonstration (the teacher
//! moves both plates at once and squeezes the crate), executed with the arms coupled
//! (eq. 16–17). Then the crate stands higher (`crate_high`, on a support): during a coupled
//! execution the teacher pushes both arms up while they approach it, so that they reach the
//! crate where it is, and lets go when the plates reach it; the recording replaces the
//! policy, which afterwards follows the original motion: lift, carry, place on the table,
//! rest. Another round follows if an execution then misses the crate's height.

use nalgebra::Vector3;

use std::path::Path;

use super::crate_task::{
    both, executed_path, run_crate, CrateExecutions, CRATE_BODY, CRATE_LIFT_M,
};
use super::objects::{jitter, place_free_body};
use super::report::{TrialOutcome, TrialRecord};
use super::teaching::{teach, teacher, Stroke};
use super::{crate_async, CrateScene, Presentation, TaskError, TrialConfig};
use crate::experiment::study::{Plan, Study, StudyError, StudySummary};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::{CRATE_PICK_X, CRATE_PLACE_X};
use crate::teacher::{Action, ActionKind, Teacher};

/// The study's own parameters (the `task` section of its configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncTask {
    /// In the bimanual demonstration the hands aim this far inside the crate's faces, m: each
    /// squeezes with the hand's force limit, which the foam records as a squeeze.
    pub demo_squeeze_m: f64,
    /// While the plates hold the crate the teacher also presses them inwards, aiming this far
    /// inside the attractor, m.
    pub press_offset_m: f64,
    /// The reshaping starts after this fraction of the time the plates took to reach the crate
    /// in the last execution.
    pub push_start_fraction: f64,
    /// Duration of each ramp in and out of the teacher's push and press, s.
    pub push_ramp_s: f64,
    /// Another round when the plates reach the crate more than this below its centre, m.
    pub height_tolerance_m: f64,
    /// Most reshaping rounds per trial.
    pub max_rounds: usize,
}

impl Default for SyncTask {
    fn default() -> SyncTask {
        SyncTask {
            demo_squeeze_m: 0.05,
            press_offset_m: 0.05,
            push_start_fraction: 0.3,
            push_ramp_s: 0.5,
            height_tolerance_m: 0.02,
            max_rounds: 3,
        }
    }
}

/// The study's complete configuration.
pub type SyncConfig = TrialConfig<SyncTask, CrateScene>;

/// The study's defaults: coupled (paper §V-B: the arms are coupled, eq. 16–17).
pub fn default_config(plan: &Plan) -> SyncConfig {
    let mut c = SyncConfig::of_plan(plan);
    c.controller.coupling = true;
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

/// One trial: the bimanual demonstration, its execution, the reshaping rounds for the higher
/// crate and `size.executions` executions there.
pub fn run_trial(
    scenes: &Scenes,
    config: &SyncConfig,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    let (p, size) = (&config.task, &config.protocol);
    let mut rng = Rng::for_unit(size.seed, "crate_sync", trial as u64);
    let session = config.session(CRATE_BODY.0);
    let hand = config.teacher;
    let crate_size = config.scene.crate_box.size;
    let low = crate_async::crate_center(scenes.low)?;
    let high = crate_async::crate_center(scenes.high)?;
    let offset = jitter(&mut rng, config.scene.start_jitter_m);
    let c = low + offset;
    let mut out = TrialOutcome::new(trial);

    // One bimanual demonstration, squeezing the crate.
    let t = teacher(&mut rng, hand, 1.0);
    let strokes: Vec<Vec<Stroke>> = Side::BOTH
        .iter()
        .map(|&s| crate_async::crate_strokes(s, c, crate_size[1], p.demo_squeeze_m, CRATE_LIFT_M))
        .collect();
    let home = Side::BOTH.map(|s| Some(crate_async::crate_home(s, low)));
    let (rec, res) = teach(
        scenes.low,
        &session,
        t,
        home,
        [Some(&strokes[0]), Some(&strokes[1])],
        |s| Ok(place_free_body(s, CRATE_BODY.1, c)?),
    )?;
    out.series("demo_both", &res.log);
    out.recording("demo_both", &rec);
    let demo_place = c + Vector3::new(CRATE_PLACE_X - CRATE_PICK_X, 0.0, 0.0);
    let mut policy = both(&rec)?;

    // Coupled execution of the demonstration, crate on the table.
    let first = run_crate(scenes.low, &session, &policy, Teacher::idle(), c)?;
    let first_err = (first.seen.object_end - demo_place).norm();

    // Reshaping rounds for the higher crate.
    let ch = high + offset;
    let mut rounds = 0;
    let mut reference = ch;
    let mut last = first;
    let mut lift_by = high.z - low.z;
    let mut reach_height = low.z + offset.z;
    while rounds < p.max_rounds && lift_by > p.height_tolerance_m {
        // From the last execution: when the plates reached the crate, when the original lift
        // came up to the new crate height, and when they let go.
        let reach = last.seen.reach_s();
        let mut t = Teacher::new(hand, Vec::new(), &mut rng);
        for (i, side) in Side::BOTH.iter().enumerate() {
            let r = reach[i].unwrap_or(0.3 * last.seen.duration_s);
            let path = executed_path(&last.result, *side);
            let join = path
                .iter()
                .find(|(t, x)| *t > r && x.z >= ch.z)
                .map_or(r + 2.0, |(t, _)| *t);
            let leave = last.seen.leave_s()[i].unwrap_or(join + 3.0);
            // Once the plates hold the higher crate, the time belief jumps to where the
            // original lift passes that height: the rest comes (join − r) earlier, and the
            // teacher stops pressing before the plates let go.
            let release = (leave - (join - r) - 0.3).max(r + 2.0 * p.push_ramp_s);
            t.push(Action {
                arm: i,
                start_s: r * p.push_start_fraction,
                end_s: release,
                kind: ActionKind::Reshape {
                    floor_z: ch.z.min(reach_height + lift_by),
                    floor_until_s: (join + p.push_ramp_s).min(release),
                    press: Vector3::new(0.0, -side.y_sign() * p.press_offset_m, 0.0),
                    press_from_s: r - 0.3,
                    ramp_s: p.push_ramp_s,
                },
            });
        }
        let corr = run_crate(scenes.high, &session, &policy, t, ch)?;
        rounds += 1;
        reference = corr.seen.object_end;
        policy = both(&corr.result.recording)?;
        out.recording(
            &format!("correction_{rounds}_reshape"),
            &corr.result.recording,
        );
        if rounds == 1 {
            out.series("correction_1", &corr.result.log);
        }
        // Check: where do the plates reach the crate now?
        last = run_crate(scenes.high, &session, &policy, Teacher::idle(), ch)?;
        (lift_by, reach_height) = match last.seen.reach_z {
            [Some(l), Some(r)] => (ch.z - 0.5 * (l + r), 0.5 * (l + r)),
            _ => (high.z - low.z, low.z),
        };
    }

    CrateExecutions {
        study: "crate_sync",
        model: scenes.high,
        params: &session,
        policy: &policy,
        nominal: high,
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
        uncorrected_error_m: Some(first_err),
        uncorrected_success: Some(first_err < size.success_radius_m),
        reference: reference.into(),
        ..TrialRecord::default()
    };
    Ok(out)
}

/// The study's one-line description (its binary's `--help`).
pub const ABOUT: &str = "Synchronous crate picking (paper §V-B, Fig. 8): one bimanual demonstration, coupled execution, then reshaping the start of the motion for a higher crate.";

/// How the study is presented.
const PRESENTATION: Presentation = Presentation {
    name: "crate_sync",
    figure_title: "crate reshaped for a higher crate (Fig. 8)",
    // Fig. 8: the reshaping round, with the teacher's push.
    figure_solid: "correction_1",
    paper_ref: "§V-B, Fig. 8",
    paper_error_m: PAPER_ERROR_M,
};

/// The study: one unit per trial.
pub struct CrateSync;

impl Study for CrateSync {
    type Config = SyncConfig;
    type Context = OwnedScenes;
    type Fragment = TrialOutcome;

    fn name(&self) -> &'static str {
        PRESENTATION.name
    }

    fn config(&self, plan: &Plan) -> Self::Config {
        default_config(plan)
    }

    fn units(&self, config: &Self::Config) -> Vec<String> {
        super::trial_units(&config.protocol)
    }

    fn unit_cost(&self) -> u32 {
        10_000
    }

    fn prepare(&self, config: &Self::Config) -> Result<OwnedScenes, StudyError> {
        Ok(OwnedScenes {
            low: super::compile(config.scene.low())?,
            high: super::compile(config.scene.high())?,
        })
    }

    fn run_unit(
        &self,
        scenes: &OwnedScenes,
        config: &Self::Config,
        index: usize,
    ) -> Result<TrialOutcome, StudyError> {
        let scenes = Scenes {
            low: &scenes.low,
            high: &scenes.high,
        };
        Ok(run_trial(&scenes, config, index)?)
    }

    fn finish(
        &self,
        config: &Self::Config,
        outcomes: Vec<TrialOutcome>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        super::finish_trials(&PRESENTATION, config, outcomes, dir, |_| String::new())
    }

    fn runs(
        &self,
        _config: &SyncConfig,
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
