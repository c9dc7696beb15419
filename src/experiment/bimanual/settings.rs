//! The configuration of a dual-arm study ([`TrialConfig`]): the shared sections, the video of
//! its trial 0 ([`VideoConfig`]) and the study's own scene and task; and the session
//! parameters its executions and corrections run with.

use crate::execution::SessionParams;
use crate::experiment::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig, Protocol};
use crate::experiment::study::{Plan, StudyError};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::teacher::person::PersonRanges;
use crate::teacher::{HandParams, Person};

/// The complete configuration of a dual-arm study: the shared sections, the video and the
/// study's own scene and task parameters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialConfig<T, S> {
    /// Trials, executions, seed, success radius, logging.
    pub protocol: Protocol,
    /// Each arm's GGP.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling.
    pub controller: ControllerConfig,
    /// How sessions start and end.
    pub execution: ExecutionConfig,
    /// The simulated person's hand.
    pub teacher: HandParams,
    /// The ranges each trial's person is drawn from (the user studies' own), or the ideal
    /// observer as a control (`people.ideal = true`). A configuration without this section
    /// gets the ranges.
    #[serde(default, deserialize_with = "crate::teacher::person::checked_ranges")]
    pub people: PersonRanges,
    /// The scene: the object and what it rests on.
    pub scene: S,
    /// The study's own parameters.
    pub task: T,
    /// The video of trial 0 (a configuration without this section, such as the manifest of a
    /// run from before videos, gets the full one).
    #[serde(default)]
    pub video: VideoConfig,
}

impl<T: Default, S: Default> TrialConfig<T, S> {
    /// The paper's sizes (5 × 5) or quick ones (1 × 2), with the plan's seed and log rate,
    /// and the sections' defaults, with what the paper's dual-arm experiments ran:
    /// - the GGP as the authors' code (`policy.uncertainty = "authors_code"`): the paper's
    ///   robot experiments were run with it (SIMPLe at bcd86cb, "final experiments done for
    ///   the last round of review"), and the text leaves the time term's clip, the look-ahead
    ///   and the belief's step open;
    /// - the arms coupled in their executions (§IV-E, K_c = 800 N/m at paper time;
    ///   `controller.coupling`), while the demonstrations and corrections are recorded
    ///   uncoupled, as the authors' system records them ([`TrialConfig::correction_session`]);
    /// - the grippers closing at the Franka Hand's bounded speed
    ///   (`execution.gripper_speed_limited`).
    pub fn of_plan(plan: &Plan) -> TrialConfig<T, S> {
        TrialConfig {
            protocol: Protocol {
                trials: if plan.quick { 1 } else { 5 },
                executions: if plan.quick { 2 } else { 5 },
                seed: plan.seed,
                log_rate_hz: plan.log_rate_hz,
                ..Protocol::default()
            },
            policy: PolicyConfig::with_uncertainty(config::Uncertainty::AuthorsCode),
            controller: ControllerConfig {
                coupling: true,
                ..ControllerConfig::default()
            },
            execution: ExecutionConfig {
                gripper_speed_limited: true,
                ..ExecutionConfig::default()
            },
            teacher: HandParams::default(),
            people: PersonRanges::default(),
            scene: S::default(),
            task: T::default(),
            video: if plan.quick {
                VideoConfig::quick()
            } else {
                VideoConfig::full()
            },
        }
    }
}

/// The video of a study's trial 0 (the `video` section): its kept runs in sequence, replayed
/// from the logged joint positions and rendered headless (EGL) without anti-aliasing or
/// shadows, the fast settings of a software renderer; encoded with libx264 through ffmpeg.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, try_from = "VideoFields")]
pub struct VideoConfig {
    /// Whether the study renders the video (false: trial 0's run folders only).
    pub enabled: bool,
    /// Frame width, pixels (even, for H.264 in yuv420p).
    pub width_px: u32,
    /// Frame height, pixels (even).
    pub height_px: u32,
    /// Frames per second (1–240).
    pub fps: u32,
    /// Simulated seconds per second of video (2: twice real time).
    pub speed: f64,
    /// The camera: one of the scene's (`front`, `top`, `side`, `left`, `right`), `free` or
    /// `free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION` (m and degrees, as
    /// `experiment::movie::camera` reads it).
    pub camera: String,
    /// libx264's constant rate factor, 0–51 (higher: smaller and blurrier; 26 keeps the three
    /// committed videos near 0.4 MB each, so that results/ stays under 20 MB).
    pub crf: u8,
}

/// The `video` section as read, checked into a [`VideoConfig`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct VideoFields {
    enabled: bool,
    width_px: u32,
    height_px: u32,
    fps: u32,
    speed: f64,
    camera: String,
    crf: u8,
}

impl TryFrom<VideoFields> for VideoConfig {
    type Error = String;

    fn try_from(f: VideoFields) -> Result<VideoConfig, String> {
        let v = VideoConfig {
            enabled: f.enabled,
            width_px: f.width_px,
            height_px: f.height_px,
            fps: f.fps,
            speed: f.speed,
            camera: f.camera,
            crf: f.crf,
        };
        v.check()?;
        Ok(v)
    }
}

/// The view of the videos: a free camera from the front, 30° above the table, looking at a point
/// between the arms' bases and the objects (where the crates and the box are carried) from
/// 1.9 m: closer than the scenes' `front` camera, which frames the whole workspace and shows
/// the 5 cm box of the hand-over only a few pixels wide at 640×360.
pub const VIDEO_CAMERA: &str = "free:0.3,0,0.25,1.9,180,-30";

impl Default for VideoConfig {
    fn default() -> VideoConfig {
        VideoConfig::full()
    }
}

impl VideoConfig {
    /// `simple reproduce`: 640×360 at 30 fps, twice real time.
    pub fn full() -> VideoConfig {
        VideoConfig {
            enabled: true,
            width_px: 640,
            height_px: 360,
            fps: 30,
            speed: 2.0,
            camera: VIDEO_CAMERA.to_owned(),
            crf: 26,
        }
    }

    /// `simple reproduce --quick`: a small, fast one (320×180 at 15 fps, four times real
    /// time), so that CI also renders and encodes a video.
    pub fn quick() -> VideoConfig {
        VideoConfig {
            width_px: 320,
            height_px: 180,
            fps: 15,
            speed: 4.0,
            crf: 28,
            ..VideoConfig::full()
        }
    }

    /// The keys (`video.KEY=VALUE`) that select the full, quick or no video, for flags that
    /// stand for them ("full", "quick", "none"); None for another name.
    pub fn preset_keys(name: &str) -> Option<Vec<String>> {
        let v = match name {
            "full" => VideoConfig::full(),
            "quick" => VideoConfig::quick(),
            "none" => {
                return Some(vec!["video.enabled=false".to_owned()]);
            }
            _ => return None,
        };
        Some(vec![
            "video.enabled=true".to_owned(),
            format!("video.width_px={}", v.width_px),
            format!("video.height_px={}", v.height_px),
            format!("video.fps={}", v.fps),
            format!("video.speed={:?}", v.speed),
            format!("video.crf={}", v.crf),
        ])
    }

    /// Whether an encoder can take these settings and the camera is one the generated scenes
    /// have (checked again against the scene when the study prepares it).
    fn check(&self) -> Result<(), String> {
        let (w, h) = (self.width_px, self.height_px);
        if !(2..=3840).contains(&w) || !(2..=2160).contains(&h) || w % 2 == 1 || h % 2 == 1 {
            return Err(format!(
                "video: width_px × height_px must be even, at least 2 and at most 3840 × 2160 \
                 (H.264 in yuv420p), not {w} × {h}"
            ));
        }
        if !(1..=240).contains(&self.fps) {
            return Err(format!("video: fps must be in 1–240, not {}", self.fps));
        }
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(format!("video: speed must be positive, not {}", self.speed));
        }
        if self.crf > 51 {
            return Err(format!(
                "video: crf must be in libx264's 0–51, not {}",
                self.crf
            ));
        }
        let named = crate::scene::cameras::names();
        let camera_ok = match self.camera.strip_prefix("free:") {
            Some(spec) => {
                let v: Vec<f64> = spec
                    .split(',')
                    .map(|t| t.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect();
                v.len() == 6 && v.iter().all(|x| x.is_finite()) && v[3] > 0.0
            }
            None => self.camera == "free" || named.contains(&self.camera.as_str()),
        };
        if !camera_ok {
            return Err(format!(
                "video: camera {:?} is none of {}, free or free:LX,LY,LZ,DISTANCE,AZIMUTH,\
                 ELEVATION (six numbers, a positive distance)",
                self.camera,
                named.join(", ")
            ));
        }
        Ok(())
    }

    /// Checks the camera against `model` (one of the study's scenes), if the video is on.
    pub fn check_camera(&self, model: &Model) -> Result<(), StudyError> {
        if self.enabled {
            crate::experiment::movie::camera(model, &self.camera)?;
        }
        Ok(())
    }

    pub(super) fn settings(&self) -> crate::experiment::movie::MovieSettings {
        crate::experiment::movie::MovieSettings {
            width: self.width_px,
            height: self.height_px,
            fps: self.fps,
            speed: self.speed,
            camera: self.camera.clone(),
            crf: self.crf,
            samples: 0,
        }
    }
}

impl<T, S> TrialConfig<T, S> {
    /// Trial `trial`'s person (None: `people.ideal`, the ideal observer of earlier
    /// versions, who sees exactly and at once) and the stream their own choices are drawn
    /// from after them (`<study>/person`, trial).
    pub fn person(&self, study: &str, trial: usize) -> (Option<Person>, Rng) {
        let stream = format!("{study}/person");
        let mut rng = Rng::for_unit(self.protocol.seed, &stream, trial as u64);
        (self.people.draw_person(&mut rng), rng)
    }

    /// The session parameters of an execution a person judges (the negative control, the
    /// check after each correction round and the final executions), following body `object`:
    /// the controller's coupling and the execution's clock as configured.
    pub fn session(&self, object: &str) -> SessionParams {
        config::session_params(
            &self.policy,
            &self.controller,
            &self.execution,
            self.protocol.log_rate_hz,
            Some(object),
        )
    }

    /// The session parameters of a demonstration or a correction round, following `object`
    /// ([`config::taught_session`]).
    pub fn correction_session(&self, object: &str) -> SessionParams {
        config::taught_session(self.session(object), &self.controller)
    }

    /// The GGP, controller and execution sections (what an environment of the task takes).
    pub fn sections(self) -> (PolicyConfig, ControllerConfig, ExecutionConfig) {
        (self.policy, self.controller, self.execution)
    }
}
