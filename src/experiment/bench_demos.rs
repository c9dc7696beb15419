//! The study `bench_demos`: complete two-arm demonstrations of one of the environments' tasks
//! by one simulated person, for the learned policies of the benchmark (issue 31). The person
//! teaches both arms at once, their hands on both plates (or grippers) in teaching mode, as
//! `user_teleop`'s kinesthetic method models them and as every study's demonstrations are
//! made ([`teach_watched`]); the object stands where the environment's `reset(seed)` puts it
//! for the attempt's seed ([`TaskSpec::object_start`]), and the environment's judge watches
//! each attempt. An attempt that fails is discarded, but its time stays on the person's clock.
//!
//! One unit per attempt (attempts 0 … `max_attempts` − 1, each with its own seed and random
//! stream, so that the bytes do not depend on `--jobs` or a shard split); finishing keeps the
//! first `kept` successful attempts in attempt order, which are the demonstrations the person
//! gives when asked for that many, and writes:
//!
//! * `attempts.csv`: every attempt, its start, verdict and time, and whether it was kept;
//! * `cost.csv`: for n = 1 … kept, the attempts and the person's time needed for n
//!   demonstrations (the benchmark's abscissa);
//! * `dataset/`: the kept demonstrations as a LeRobotDataset v3.0 in the environments' layout
//!   (`observation.state` 16, `observation.environment_state` 7, `action` 16: each frame's
//!   action is the next frame's pose, what a kinesthetic demonstration shows), episode k the
//!   k-th kept attempt;
//! * `person.json`: the person;
//! * `manifest.json`.

use std::path::Path;
use std::sync::Arc;

use nalgebra::Vector3;

use super::bimanual::crate_async::crate_strokes;
use super::bimanual::crate_sync::SyncTask;
use super::bimanual::crate_task::{crate_target, CRATE_BODY};
use super::bimanual::handover::{pick_place_strokes, rest, spots, HandoverTask, BOX_BODY};
use super::bimanual::objects::place_free_body;
use super::bimanual::teaching::{demonstration_actions, teach_watched, teacher, Stroke};
use super::bimanual::RunKind;
use super::env::{Task, TaskSpec};
use super::lerobot::{EpisodeSource, ExportOptions};
use super::study::{Metric, Plan, ResultRow, RunRow, Study, StudyError, StudySummary};
use crate::execution::{LogRow, QposFrame};
use crate::io::layered::Layers;
use crate::mujoco::{MjError, Model};
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::person::{Person, PersonRanges};
use crate::teacher::{failure_names, HandParams, TaskJudge, Teacher};

/// The `demos` section.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemosSection {
    /// The environment: `CrateSync-v0`, `CrateAsync-v0` or `Handover-v0` (or the study's
    /// name).
    pub task: String,
    /// Successful demonstrations to keep (50: the benchmark's largest N).
    pub kept: usize,
    /// Attempts made at most (a person who cannot give `kept` in this many stops; the
    /// dataset then holds fewer, and the summary says so).
    pub max_attempts: usize,
    /// The seed of the person and of every attempt's hand (the starts come from the
    /// attempts' episode seeds).
    pub seed: u64,
    /// Attempt k's object start is the environment's for `reset(seed = first_episode_seed +
    /// k)` (the benchmark evaluates at other seeds).
    pub first_episode_seed: u64,
    /// Frames per second of the dataset (the environments' 30 Hz policy rate).
    pub fps: u32,
}

/// The study's configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemosConfig {
    /// What is demonstrated and how many.
    pub demos: DemosSection,
    /// `KEY=VALUE` settings of the environment's configuration (its `scene`, `env`, ...
    /// sections, as `Config.env(task, ...)` takes them in Python): e.g.
    /// `scene.start_jitter_m=0.03` for the benchmark's wide spread.
    pub env: Vec<String>,
    /// The person's hand.
    pub teacher: HandParams,
    /// The ranges the person is drawn from (the studies' own).
    #[serde(default, deserialize_with = "crate::teacher::person::checked_ranges")]
    pub people: PersonRanges,
}

/// What the units share: the resolved task and its scene.
pub struct DemosContext {
    spec: TaskSpec,
    model: Arc<Model>,
    person: Option<Person>,
}

/// One attempt, judged.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct AttemptFragment {
    /// Its index.
    pub attempt: usize,
    /// The environment's episode seed of its start.
    pub episode_seed: u64,
    /// The object's start offset from its nominal place, world x and y, m.
    pub offset_m: [f64; 2],
    /// The judge's verdict.
    pub success: bool,
    /// What failed (`+`-joined names; empty: success).
    pub failures: String,
    /// The object's end from the target, m.
    pub error_m: f64,
    /// The session's time on the person's clock, s.
    pub duration_s: f64,
    /// Their hands on the robot (the longer of the two hands' engaged times), s.
    pub hands_on_s: f64,
    /// Its log (both arms; the approach is dropped by the export).
    pub log: Vec<LogRow>,
    /// The scene's joint positions at the log's instants.
    pub frames: Vec<QposFrame>,
}

/// One row of `attempts.csv`.
struct AttemptRow<'a> {
    a: &'a AttemptFragment,
    kept: Option<usize>,
    clock_s: f64,
}

crate::csv_record!(AttemptRow<'_> as r {
    "attempt" => r.a.attempt,
    "episode_seed" => r.a.episode_seed,
    "object_dx_m" => r.a.offset_m[0],
    "object_dy_m" => r.a.offset_m[1],
    "success" => r.a.success,
    "failures" => r.a.failures.as_str(),
    "error_m" => r.a.error_m,
    "duration_s" => r.a.duration_s,
    "hands_on_s" => r.a.hands_on_s,
    "kept_episode" => r.kept,
    "person_clock_s" => r.clock_s,
});

/// One row of `cost.csv`.
struct CostRow {
    n: usize,
    attempts: usize,
    person_time_s: f64,
    hands_on_s: f64,
}

crate::csv_record!(CostRow as r {
    "demonstrations" => r.n,
    "attempts" => r.attempts,
    "person_time_s" => r.person_time_s,
    "hands_on_s" => r.hands_on_s,
});

/// The study.
pub struct BenchDemos;

impl DemosConfig {
    fn task(&self) -> Result<Task, StudyError> {
        Task::from_name(&self.demos.task).ok_or_else(|| {
            invalid(format!(
                "demos.task: {:?} is none of CrateSync-v0, CrateAsync-v0, Handover-v0",
                self.demos.task
            ))
        })
    }

    fn spec(&self) -> Result<TaskSpec, StudyError> {
        let mut layers = Layers::new();
        for s in &self.env {
            layers.set(s).map_err(|e| invalid(format!("env: {e}")))?;
        }
        TaskSpec::resolve(self.task()?, &layers).map_err(|e| invalid(format!("env: {e}")))
    }
}

fn invalid(message: String) -> StudyError {
    StudyError::Engine(MjError::InvalidInput(message))
}

/// The strokes of a complete two-arm demonstration of `spec`'s task with the object at `c`,
/// each arm's with its delay after the demonstration starts (s), given the person's
/// `teacher` and the arms' positions at the start `from` (left, right).
fn strokes(
    spec: &TaskSpec,
    model: &Model,
    teacher: &Teacher,
    c: Vector3<f64>,
    from: [Vector3<f64>; 2],
) -> Result<[(Vec<Stroke>, f64); 2], StudyError> {
    let size = spec.scene.objects.first().map_or([0.0; 3], |o| o.size);
    Ok(match spec.task {
        Task::CrateSync | Task::CrateAsync => {
            // Both plates together, squeezing as crate_sync's demonstration does, put down on
            // the target (on the table; CrateSync's crate starts on its support).
            let t = SyncTask::default();
            let target = crate_target(size[2]);
            Side::BOTH.map(|s| {
                let mut st = crate_strokes(s, c, size[1], t.demo_squeeze_m, t.demo_lift_m, target);
                lower_put_down(&mut st, c.z, target.z);
                (st, 0.0)
            })
        }
        Task::Handover => {
            // The right arm takes the box to the centre line, then the left takes it from
            // there and places it: the left starts once the right's part is over.
            let spots = spots(model)?;
            let carry = HandoverTask::default().carry_z_m;
            let right = pick_place_strokes(c, spots.handover, rest(Side::Right), carry);
            let left = pick_place_strokes(spots.handover, spots.place, rest(Side::Left), carry);
            let (_, right_end) = demonstration_actions(teacher, 1, from[1], 0.0, &right);
            [(left, right_end + HANDOVER_PAUSE_S), (right, 0.0)]
        }
    })
}

/// Between the right arm's part of a hand-over demonstration and the left's, s (our choice: a
/// person lets go of one arm and takes the other).
const HANDOVER_PAUSE_S: f64 = 0.5;

/// Moves the strokes' put-down from the pick height `from_z` to `to_z` (the crate's centre
/// on the table): crate_strokes puts the crate down at the height it was picked at.
fn lower_put_down(strokes: &mut [Stroke], from_z: f64, to_z: f64) {
    let dz = to_z - from_z;
    // The put-down is the last five strokes (over the target at the carry height, down, a
    // dwell, away, up); the two of them at the pick height (down and away) move.
    let n = strokes.len();
    for s in strokes.iter_mut().skip(n.saturating_sub(5)) {
        if let Stroke::Move(w) = s {
            if (w.pos.z - from_z).abs() < 0.01 {
                w.pos.z += dz;
            }
        }
    }
}

impl Study for BenchDemos {
    type Config = DemosConfig;
    type Context = DemosContext;
    type Fragment = AttemptFragment;

    fn name(&self) -> &'static str {
        "bench_demos"
    }

    fn config(&self, plan: &Plan) -> DemosConfig {
        DemosConfig {
            demos: DemosSection {
                task: Task::CrateSync.gym_name().to_owned(),
                kept: if plan.quick { 2 } else { 50 },
                max_attempts: if plan.quick { 3 } else { 75 },
                seed: plan.seed,
                first_episode_seed: 1_000_000,
                fps: 30,
            },
            env: Vec::new(),
            teacher: HandParams::default(),
            people: PersonRanges::default(),
        }
    }

    fn units(&self, config: &DemosConfig) -> Vec<String> {
        (0..config.demos.max_attempts)
            .map(|k| format!("attempt-{k:03}"))
            .collect()
    }

    fn unit_cost(&self) -> u32 {
        10
    }

    fn prepare(&self, config: &DemosConfig) -> Result<DemosContext, StudyError> {
        if config.demos.kept == 0 || config.demos.kept > config.demos.max_attempts {
            return Err(invalid(format!(
                "demos.kept = {} must be in 1 ..= demos.max_attempts ({})",
                config.demos.kept, config.demos.max_attempts
            )));
        }
        let spec = config.spec()?;
        if f64::from(config.demos.fps) > spec.params.log_rate_hz {
            return Err(invalid(format!(
                "demos.fps = {} is above the session's log rate ({} Hz)",
                config.demos.fps, spec.params.log_rate_hz
            )));
        }
        let model = Arc::new(spec.model()?);
        let mut rng = Rng::for_unit(config.demos.seed, "bench_demos/person", 0);
        let person = config.people.draw_person(&mut rng);
        Ok(DemosContext {
            spec,
            model,
            person,
        })
    }

    fn run_unit(
        &self,
        ctx: &DemosContext,
        config: &DemosConfig,
        index: usize,
    ) -> Result<AttemptFragment, StudyError> {
        let (spec, model) = (&ctx.spec, ctx.model.as_ref());
        let episode_seed = config.demos.first_episode_seed + index as u64;
        let c = spec.object_start(model, episode_seed)?;
        let offset = c - spec.nominal_object(model)?;
        let mut rng = Rng::for_unit(config.demos.seed, "bench_demos/attempt", index as u64);
        let t = teacher(&mut rng, config.teacher, 1.0, ctx.person.as_ref());
        let home = spec.home(model)?;
        let st = strokes(spec, model, &t, c, home.map(|h| h.0))?;
        let mut judge = TaskJudge::new(spec.criteria(model)?, 2);
        let body = match spec.task {
            Task::Handover => BOX_BODY.1,
            _ => CRATE_BODY.1,
        };
        let (_, result) = teach_watched(
            model,
            &spec.taught,
            t,
            home.map(Some),
            [Some((&st[0].0[..], st[0].1)), Some((&st[1].0[..], st[1].1))],
            |s| Ok(place_free_body(s, body, c)?),
            |obs| judge.observe(obs),
        )?;
        let v = judge.verdict();
        let hands_on_s = result
            .effort
            .iter()
            .map(|e| e.engaged_s)
            .fold(0.0, f64::max);
        Ok(AttemptFragment {
            attempt: index,
            episode_seed,
            offset_m: [offset.x, offset.y],
            success: v.success(),
            failures: failure_names(&v.failures),
            error_m: v.error_m,
            duration_s: result.duration,
            hands_on_s,
            log: result.log,
            frames: result.frames,
        })
    }

    fn finish(
        &self,
        config: &DemosConfig,
        fragments: Vec<AttemptFragment>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let ctx = self.prepare(config)?;
        // The first `kept` successes, in attempt order; the attempts after the last of them
        // were never made.
        let mut kept_index = vec![None; fragments.len()];
        let mut n = 0;
        let mut last = fragments.len();
        for (i, f) in fragments.iter().enumerate() {
            if f.success && n < config.demos.kept {
                kept_index[i] = Some(n);
                n += 1;
                if n == config.demos.kept {
                    last = i + 1;
                }
            }
        }
        let (mut clock, mut hands) = (0.0, 0.0);
        let mut rows = Vec::new();
        let mut cost = Vec::new();
        for (i, f) in fragments.iter().take(last).enumerate() {
            clock += f.duration_s;
            hands += f.hands_on_s;
            rows.push(AttemptRow {
                a: f,
                kept: kept_index[i],
                clock_s: clock,
            });
            if let Some(k) = kept_index[i] {
                cost.push(CostRow {
                    n: k + 1,
                    attempts: i + 1,
                    person_time_s: clock,
                    hands_on_s: hands,
                });
            }
        }
        crate::io::csv::write(&dir.join("attempts.csv"), &rows)?;
        crate::io::csv::write(&dir.join("cost.csv"), &cost)?;
        let person = crate::io::json::to_pretty(&ctx.person);
        crate::io::write_atomic(&dir.join("person.json"), person.as_bytes())?;
        let task = ctx.spec.task;
        let sources: Vec<EpisodeSource> = fragments
            .iter()
            .zip(&kept_index)
            .filter_map(|(f, k)| k.map(|k| (f, k)))
            .map(|(f, k)| {
                let name = format!("bench_demos/attempt_{:03}", f.attempt);
                let params = serde_json::json!({
                    "attempt": f.attempt,
                    "episode": k,
                    "episode_seed": f.episode_seed,
                    "object_offset_m": f.offset_m,
                    "duration_s": f.duration_s,
                    "task": task.gym_name(),
                });
                EpisodeSource {
                    source: name.clone(),
                    kind: RunKind::Demonstration,
                    task: task.instruction().to_owned(),
                    model: ctx.model.clone(),
                    log: f.log.clone(),
                    frames: f.frames.clone(),
                    manifest: EpisodeSource::manifest(&name, &params),
                }
            })
            .collect();
        let episodes = sources.len();
        if !sources.is_empty() {
            let opts = ExportOptions {
                always_gripper: true,
                ..ExportOptions::without_video(config.demos.fps)
            };
            let prepared = super::lerobot::prepare(sources, &opts)?;
            let ds = dir.join("dataset");
            std::fs::create_dir_all(&ds).map_err(|e| crate::io::IoError::new(&ds, e))?;
            super::lerobot::write_into(&ds, &prepared, &opts, &|_| {})?;
        }
        crate::io::write_manifest(dir, "bench_demos", config)?;
        let made = rows.len();
        let time = cost.last().map_or(clock, |c| c.person_time_s);
        Ok(StudySummary {
            rows: vec![ResultRow {
                what: format!("bench_demos ({})", task.gym_name()),
                ours: format!(
                    "{episodes} of {} demonstrations kept from {made} attempts in {time:.0} s of \
                     the person's time{}",
                    config.demos.kept,
                    if episodes < config.demos.kept {
                        " (fewer than asked: the attempts ran out)"
                    } else {
                        ""
                    }
                ),
                paper: "not in the paper: the learned policies' demonstrations".to_owned(),
            }],
            figures: Vec::new(),
        })
    }

    fn runs(&self, _config: &DemosConfig, fragments: &[AttemptFragment]) -> Vec<RunRow> {
        fragments
            .iter()
            .map(|f| RunRow {
                trial: None,
                item: Some(f.attempt),
                label: "attempt".to_owned(),
                metrics: vec![
                    ("success", Metric::from(f.success)),
                    ("error_m", Metric::from(f.error_m)),
                    ("duration_s", Metric::from(f.duration_s)),
                    ("hands_on_s", Metric::from(f.hands_on_s)),
                ],
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &["success", "duration_s"]
    }

    fn seed_key(&self) -> Option<&'static str> {
        Some("demos.seed")
    }
}
