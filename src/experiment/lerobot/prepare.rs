//! What an export takes and checks before anything is written: the runs to become episodes
//! ([`EpisodeSource`]), how to export them ([`ExportOptions`]), and [`prepare`], which
//! resamples every run and checks its cameras, so that every input error surfaces first.

use std::sync::Arc;

use super::episode::{self, Resampled};
use super::error::ExportError;
use super::features::{ActionRule, StateProfile};
use crate::execution::{LogRow, QposFrame};
use crate::experiment::bimanual::RunKind;
use crate::experiment::movie::MovieError;
use crate::mujoco::Model;

/// One run to become an episode.
#[derive(Debug, Clone)]
pub struct EpisodeSource {
    /// Where it came from: the run folder as given, or `STUDY/trial_K/runs/NAME`.
    pub source: String,
    /// What the run was.
    pub kind: RunKind,
    /// The episode's task text.
    pub task: String,
    /// The scene it ran in.
    pub model: Arc<Model>,
    /// Its log, both arms (the approach is dropped here).
    pub log: Vec<LogRow>,
    /// The scene's joint positions at the log's instants.
    pub frames: Vec<QposFrame>,
    /// Its manifest (what made it, with which parameters; its verdict, if judged).
    pub manifest: serde_json::Value,
}

/// How to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Frames per second.
    pub fps: u32,
    /// Cameras of the scene to render (`observation.images.<camera>`); none: no video.
    pub cameras: Vec<String>,
    /// Video frame size, pixels (even).
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// libx264's constant rate factor of the videos.
    pub crf: u8,
    /// What `observation.state` and `action` hold.
    pub state: StateProfile,
    /// `robot_type` in info.json.
    pub robot_type: String,
    /// A gripper entry per arm in the state and the action even when no arm has a gripper
    /// (0 for a plate): the environments' layout, 16 numbers.
    pub always_gripper: bool,
}

impl ExportOptions {
    /// Tool poses at `fps`, no video (what the committed example and the benchmark's
    /// demonstrations write).
    pub fn without_video(fps: u32) -> ExportOptions {
        ExportOptions {
            fps,
            cameras: Vec::new(),
            width: 0,
            height: 0,
            crf: 23,
            state: StateProfile::Pose,
            robot_type: ROBOT_TYPE.to_owned(),
            always_gripper: false,
        }
    }
}

impl EpisodeSource {
    /// The manifest an episode carries for the run `name`, made with `params`.
    pub fn manifest(name: &str, params: &impl serde::Serialize) -> serde_json::Value {
        let manifest = crate::io::Manifest {
            experiment: name,
            crate_version: env!("CARGO_PKG_VERSION"),
            git_revision: crate::io::git_revision(),
            mujoco_version: crate::mujoco::library_version(),
            config: params,
            about: None,
        };
        serde_json::to_value(&manifest).expect("plain data serialises")
    }
}

/// What the export needs from lerobot's `robot_type` for our arms.
pub const ROBOT_TYPE: &str = "bimanual_panda";

/// Runs checked and resampled, ready to write.
pub struct Prepared {
    pub(super) sources: Vec<EpisodeSource>,
    pub(super) episodes: Vec<(Resampled, ActionRule)>,
}

impl Prepared {
    /// Frames in all.
    pub fn frames(&self) -> usize {
        self.episodes.iter().map(|(e, _)| e.times.len()).sum()
    }

    /// Episodes.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }
}

/// Checks and resamples every run: all input errors surface here, before anything is
/// written.
pub fn prepare(sources: Vec<EpisodeSource>, opts: &ExportOptions) -> Result<Prepared, ExportError> {
    if sources.is_empty() {
        return Err(ExportError::NoEpisodes);
    }
    let mut episodes = Vec::with_capacity(sources.len());
    for s in &sources {
        let e = episode::resample(&s.model, &s.log, &s.frames, opts.fps).map_err(|error| {
            ExportError::Episode {
                run: s.source.clone(),
                error,
            }
        })?;
        for cam in &opts.cameras {
            let named = if cam.starts_with("free") {
                Err(MovieError::NoCamera {
                    name: cam.clone(),
                    available: "a named camera of the scene (a free camera has no name for \
                                the feature key)"
                        .to_owned(),
                })
            } else {
                crate::experiment::movie::camera(&s.model, cam).map(|_| ())
            };
            named.map_err(|error| ExportError::Camera {
                run: s.source.clone(),
                error,
            })?;
        }
        let rule = match (opts.state, s.kind) {
            (StateProfile::Joints, _) => ActionRule::NextFrame,
            (_, RunKind::Demonstration | RunKind::Correction) => ActionRule::NextFrame,
            _ => ActionRule::Attractor,
        };
        episodes.push((e, rule));
    }
    Ok(Prepared { sources, episodes })
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportReport {
    /// Episodes.
    pub episodes: usize,
    /// Frames (rows).
    pub frames: usize,
    /// Video frames encoded (frames × cameras).
    pub video_frames: usize,
}
