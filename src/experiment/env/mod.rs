//! The three dual-arm tasks as step-at-a-time environments (what the Python package's
//! Gymnasium environments `SimpleBimanual/CrateSync-v0`, `CrateAsync-v0` and `Handover-v0`
//! run): each task's scene, followed object, start poses and judge, configured with the same
//! sections as its study (`policy`, `controller`, `execution`, `scene`) plus an `env` section;
//! [`Episode`] is one seeded episode of it.
//!
//! Each task is the setting of its study's executions, its GGP, controller and execution
//! sections taken from the study's defaults: CrateSync-v0 is §V-B's crate on its support,
//! CrateAsync-v0 §V-A's crate on the table, Handover-v0 §V-C's box with the binary grasp, each
//! with the arms coupled (eq. 16–17) and the grippers at the Franka Hand's speed. The arms start at the study's
//! home poses (where its demonstrations start), the object is put down within the scene's
//! `start_jitter_m` from the episode's seed, and a person judges the run as in the study
//! ([`TaskJudge`](crate::teacher::TaskJudge), with the study's criteria).

mod episode;

pub use episode::{Episode, EpisodeError, StepInfo, ACTION_LEN, AGENT_POS_LEN, ENV_STATE_LEN};

use nalgebra::{UnitQuaternion, Vector3};

use super::bimanual::crate_async::{crate_center, crate_home, CrateAsync};
use super::bimanual::crate_task::{crate_criteria, crate_target, CRATE_BODY, CRATE_LIFT_M};
use super::bimanual::handover::{grasp_orientation, ready, BOX_BODY, GRASP_Z};
use super::bimanual::objects::jitter;
use super::bimanual::{crate_sync, handover, DualArmTask};
use super::bimanual::{BoxScene, CrateScene};
use super::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig, Protocol};
use super::study::Plan;
use crate::execution::SessionParams;
use crate::io::layered::{to_toml, ConfigError, Layers};
use crate::mujoco::{MjError, Model};
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::SceneParams;
use crate::teacher::Criteria;

/// An arm's home pose: the hand's position (world frame, m) and orientation.
pub type HomePose = (Vector3<f64>, UnitQuaternion<f64>);

/// One of the dual-arm tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// §V-B: the crate on its support, both plates together, the arms coupled.
    CrateSync,
    /// §V-A: the crate on the table, the arms uncoupled.
    CrateAsync,
    /// §V-C: the box handed from the right gripper to the left and placed.
    Handover,
}

impl Task {
    /// Every task, in the order of the paper.
    pub const ALL: [Task; 3] = [Task::CrateAsync, Task::CrateSync, Task::Handover];

    /// The study's name, which is the task's (`crate_sync`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Task::CrateSync => "crate_sync",
            Task::CrateAsync => "crate_async",
            Task::Handover => "handover",
        }
    }

    /// The task of a study name, or of a Gymnasium id's tail (`CrateSync-v0`).
    pub fn from_name(name: &str) -> Option<Task> {
        let n = name.trim_start_matches("SimpleBimanual/");
        Task::ALL
            .into_iter()
            .find(|t| t.name() == n || t.gym_name() == n)
    }

    /// The Gymnasium environment's name, without the namespace.
    pub fn gym_name(self) -> &'static str {
        match self {
            Task::CrateSync => "CrateSync-v0",
            Task::CrateAsync => "CrateAsync-v0",
            Task::Handover => "Handover-v0",
        }
    }

    /// What a person is asked to do (the task string of a LeRobot export).
    pub fn instruction(self) -> &'static str {
        match self {
            Task::CrateSync => "lift the crate with both plates and put it on the target",
            Task::CrateAsync => {
                "squeeze the crate between both plates, lift it and put it on the target"
            }
            Task::Handover => {
                "hand the box from the right gripper to the left gripper and place it"
            }
        }
    }
}

/// The `env` section: how long an episode may last and how it is seen and judged.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSection {
    /// Policy steps before an episode is truncated, at `policy.rate_hz`; at most 100 000. The
    /// default is longer than every committed execution of the task's study
    /// ([`Task::default_max_steps`]: 900, 30 s, for the crates, 1800 for the hand-over).
    #[serde(deserialize_with = "config::bounded::count::<_, 100_000>")]
    pub max_steps: usize,
    /// The camera of `pixels` and `render()`: one of the scene's (`front`, `top`, `side`,
    /// `left`, `right`), `free` or `free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION`.
    pub camera: String,
    /// Width of the rendered images, pixels (1–3840).
    pub width_px: u32,
    /// Height, pixels (1–2160).
    pub height_px: u32,
    /// Success: the object ends within this of the target, m (the studies' 5 cm).
    pub success_radius_m: f64,
    /// ... tilted less than this, degrees (10°).
    pub success_tilt_deg: f64,
    /// ... slipping less than this in the grasp, m (1 cm).
    pub slip_max_m: f64,
    /// The crate tasks: the plates arrive within this time of each other, s (0.5).
    pub sync_tolerance_s: f64,
}

impl Default for EnvSection {
    fn default() -> EnvSection {
        let p = Protocol::default();
        EnvSection {
            max_steps: 900,
            camera: super::bimanual::VIDEO_CAMERA.to_owned(),
            width_px: 320,
            height_px: 240,
            success_radius_m: p.success_radius_m,
            success_tilt_deg: p.success_tilt_deg,
            slip_max_m: p.slip_max_m,
            sync_tolerance_s: 0.5,
        }
    }
}

/// A task's complete configuration: the study's shared sections and scene, and `env`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig<S> {
    /// The GGP of a SIMPLe policy run in the environment; `rate_hz` is the step rate.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling.
    pub controller: ControllerConfig,
    /// The approach to the start poses and the gripper rule.
    pub execution: ExecutionConfig,
    /// The scene.
    pub scene: S,
    /// The episode.
    pub env: EnvSection,
}

impl<S: Default> EnvConfig<S> {
    /// The defaults of `task`: the GGP, controller and execution sections its study's
    /// executions run with (one source: the study's own defaults), the scene's defaults and
    /// an episode of `max_steps`.
    fn of_task(task: Task, max_steps: usize) -> EnvConfig<S> {
        // The sections do not depend on the plan's sizes, seed or log rate.
        let plan = Plan {
            quick: false,
            seed: 0,
            log_rate_hz: 50.0,
        };
        let (policy, controller, execution) = match task {
            Task::CrateSync => crate_sync::default_config(&plan).sections(),
            Task::CrateAsync => CrateAsync.config(&plan).sections(),
            Task::Handover => handover::default_config(&plan).sections(),
        };
        EnvConfig {
            policy,
            controller,
            execution,
            scene: S::default(),
            env: EnvSection {
                max_steps,
                ..EnvSection::default()
            },
        }
    }
}

impl Task {
    /// Policy steps of an episode by default (at 30 Hz): 900 (30 s) for the crate tasks,
    /// whose studies' executions end within 25 s; 1800 (60 s) for the hand-over, a sequence
    /// of two pick-and-places whose study's executions last 43 s (results/handover,
    /// executions.csv `duration_s`; the corrected recording 40.3 s).
    pub fn default_max_steps(self) -> usize {
        match self {
            Task::Handover => 1800,
            _ => 900,
        }
    }
}

/// A task resolved from its configuration: everything an episode needs.
#[derive(Debug, Clone)]
pub struct TaskSpec {
    /// Which task.
    pub task: Task,
    /// The scene as configured.
    pub scene: SceneParams,
    /// The session parameters of an episode (controller, coupling, rate, gripper rule,
    /// object).
    pub params: SessionParams,
    /// ... of a person's demonstration of the task, as the study records its demonstrations
    /// and corrections ([`config::taught_session`]).
    pub taught: SessionParams,
    /// The GGP's parameters, for a SIMPLe policy.
    pub policy: PolicyConfig,
    /// The object is put down within ± this of its nominal position on x and y, m.
    pub jitter_m: f64,
    /// The episode section.
    pub env: EnvSection,
    /// The resolved configuration, as TOML.
    pub toml: String,
}

/// Why a task could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum EnvSetupError {
    /// The configuration is wrong (unknown key, bad value).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The configuration is valid but describes no usable environment.
    #[error("{0}")]
    Invalid(String),
    /// The scene does not compile, or lacks a name the task needs.
    #[error(transparent)]
    Engine(#[from] MjError),
}

impl TaskSpec {
    /// `task` with its defaults and then `layers` applied (files and `key=value` sets, as
    /// `simple run --config/--set`).
    pub fn resolve(task: Task, layers: &Layers) -> Result<TaskSpec, EnvSetupError> {
        let (scene, jitter, common, toml) = match task {
            Task::CrateSync | Task::CrateAsync => {
                let c: EnvConfig<CrateScene> =
                    layers.resolve(&EnvConfig::of_task(task, task.default_max_steps()))?;
                let scene = if task == Task::CrateSync {
                    c.scene.high()
                } else {
                    c.scene.low()
                };
                let toml = to_toml(&c);
                (
                    scene,
                    c.scene.start_jitter_m,
                    (c.policy, c.controller, c.execution, c.env),
                    toml,
                )
            }
            Task::Handover => {
                let c: EnvConfig<BoxScene> =
                    layers.resolve(&EnvConfig::of_task(task, task.default_max_steps()))?;
                let toml = to_toml(&c);
                (
                    c.scene.scene(),
                    c.scene.start_jitter_m,
                    (c.policy, c.controller, c.execution, c.env),
                    toml,
                )
            }
        };
        let (policy, controller, execution, env) = common;
        let object = match task {
            Task::Handover => BOX_BODY.0,
            _ => CRATE_BODY.0,
        };
        let params = config::session_params(&policy, &controller, &execution, 50.0, Some(object));
        let taught = config::taught_session(params.clone(), &controller);
        if !(params.rate_hz.is_finite() && (1.0..=1000.0).contains(&params.rate_hz)) {
            return Err(EnvSetupError::Invalid(format!(
                "policy.rate_hz must be from 1 to 1000 (the control rate), not {}",
                params.rate_hz
            )));
        }
        let (w, h) = (env.width_px, env.height_px);
        if !(1..=3840).contains(&w) || !(1..=2160).contains(&h) {
            return Err(EnvSetupError::Invalid(format!(
                "env.width_px × env.height_px must be within 3840 × 2160, not {w} × {h}"
            )));
        }
        if !(jitter.is_finite() && (0.0..=0.1).contains(&jitter)) {
            return Err(EnvSetupError::Invalid(format!(
                "scene.start_jitter_m must be from 0 to 0.1 m, not {jitter}"
            )));
        }
        Ok(TaskSpec {
            task,
            scene,
            params,
            taught,
            policy,
            jitter_m: jitter,
            env,
            toml,
        })
    }

    /// The compiled scene.
    pub fn model(&self) -> Result<Model, MjError> {
        Model::from_xml_str(&self.scene.to_mjcf())
    }

    /// Where the followed object stands in `model` before it is jittered, world frame, m.
    pub fn nominal_object(&self, model: &Model) -> Result<Vector3<f64>, MjError> {
        match self.task {
            Task::Handover => Ok(Vector3::from(model.body_pos(model.body(BOX_BODY.0)?))),
            _ => crate_center(model).map_err(|e| MjError::InvalidInput(e.to_string())),
        }
    }

    /// Where the object stands at the start of the episode of `seed`: its nominal place plus
    /// a uniform offset within ± `jitter_m` on x and y drawn from the seed (what `reset(seed)`
    /// does; the benchmark's demonstrations start there too).
    pub fn object_start(&self, model: &Model, seed: u64) -> Result<Vector3<f64>, MjError> {
        let mut rng = Rng::for_unit(seed, &format!("env/{}", self.task.name()), 0);
        let offset = jitter(&mut rng, self.jitter_m);
        Ok(self.nominal_object(model)? + offset)
    }

    /// The arms' home poses, where the study's demonstrations start (left, right).
    pub fn home(&self, model: &Model) -> Result<[HomePose; 2], MjError> {
        Ok(match self.task {
            Task::Handover => Side::BOTH.map(|s| (ready(s), grasp_orientation())),
            _ => {
                let nominal = self.nominal_object(model)?;
                Side::BOTH.map(|s| crate_home(s, nominal))
            }
        })
    }

    /// How a person judges an episode, as the study judges its executions.
    pub fn criteria(&self, model: &Model) -> Result<Criteria, MjError> {
        let e = &self.env;
        let protocol = Protocol {
            success_radius_m: e.success_radius_m,
            success_tilt_deg: e.success_tilt_deg,
            slip_max_m: e.slip_max_m,
            ..Protocol::default()
        };
        // FreeBox sizes are full sizes (the crate's size_m).
        let crate_height = self.scene.objects.first().map_or(0.0, |o| o.size[2]);
        Ok(match self.task {
            // Lifted: off the support (the crate ends lower, on the table), as crate_sync.
            Task::CrateSync => Criteria {
                lift_min_m: 0.02,
                ..crate_criteria(crate_target(crate_height), &protocol, e.sync_tolerance_s)
            },
            Task::CrateAsync => Criteria {
                lift_min_m: 0.5 * CRATE_LIFT_M,
                ..crate_criteria(crate_target(crate_height), &protocol, e.sync_tolerance_s)
            },
            Task::Handover => {
                let start = self.nominal_object(model)?;
                let mut data = crate::mujoco::Data::new(model)?;
                data.forward()?;
                let place = Vector3::from(data.site_pos(model.site("box_place")?));
                let carry_z = super::bimanual::handover::HandoverTask::default().carry_z_m;
                Criteria {
                    target: Vector3::new(place.x, place.y, start.z),
                    radius_m: e.success_radius_m,
                    tilt_max_rad: e.success_tilt_deg.to_radians(),
                    lift_min_m: 0.5 * (carry_z - GRASP_Z),
                    slip_max_m: e.slip_max_m,
                    step_tolerance_s: None,
                    arrive_m: 0.01,
                }
            }
        })
    }
}

/// The configuration of one session, as `simple execute` runs it: the three sections every
/// study shares, with their defaults (uncoupled; `controller.coupling = true` is `--coupled`).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// Each arm's GGP; `rate_hz` is the policy and recording rate.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling.
    pub controller: ControllerConfig,
    /// How the session starts and ends.
    pub execution: ExecutionConfig,
}

impl SessionConfig {
    /// The session parameters (log rate 50 Hz, no followed object).
    pub fn session_params(&self) -> SessionParams {
        config::session_params(&self.policy, &self.controller, &self.execution, 50.0, None)
    }
}

/// The resolved configuration of `task` as TOML (what `--print-config` shows for a study).
pub fn config_toml(task: Task, layers: &Layers) -> Result<String, EnvSetupError> {
    Ok(TaskSpec::resolve(task, layers)?.toml)
}
