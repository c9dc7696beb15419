//! `simple render RUN_DIR`: a video (or PNG frames) of a logged run, replayed from its joint
//! positions. A run folder is what `simple execute` writes, or one of a dual-arm study's
//! `trial_0/runs/<run>/` folders: `trajectory.csv` (the overlay's phase, stiffness, σ and
//! force), `qpos.csv` (the scene's joint positions at the log rate) and `manifest.json`
//! (which names the scene: the MJCF file, which a study's run folder holds as `scene.xml`, or
//! a generated preset).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{ArgError, CliError};
use crate::execution::replay::{self, ReplayError, RunScene};
use crate::experiment::movie::{self, MovieError, MovieSettings, Outputs, Segment};
use crate::mujoco::render::MAX_PIXELS;
use crate::mujoco::Model;
use crate::scene::SceneParams;

/// The flags of `simple render`, as parsed.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The run folder: written by `simple execute`, or a study's `trial_0/runs/RUN`.
    pub run_dir: PathBuf,
    /// The MP4 to write (H.264 through Debian's ffmpeg).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also (or instead) write every frame as DIR/frame_00000.png, ...
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Camera: front, top, side, left or right (the generated scenes' cameras), any camera of
    /// the scene, free (MuJoCo's default view), or free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION (a
    /// view of the point (LX, LY, LZ) m from DISTANCE m, angles in degrees, e.g.
    /// free:0.3,0,0.3,1.8,180,-25).
    #[arg(long, default_value = "front")]
    pub camera: String,
    /// Simulated seconds per second of video (2 plays twice as fast as real time).
    #[arg(long, default_value_t = 1.0, value_parser = speed)]
    pub speed: f64,
    /// Frame size WIDTHxHEIGHT, pixels, both even (H.264 in yuv420p).
    #[arg(long, default_value = "640x480", value_parser = resolution)]
    pub resolution: (u32, u32),
    /// Frames per second of the video (1–120).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=120))]
    pub fps: u32,
    /// libx264's constant rate factor, 0–51: lower is better and larger (23 is its default).
    #[arg(long, default_value_t = 23, value_parser = clap::value_parser!(u8).range(0..=51))]
    pub crf: u8,
    /// Anti-aliasing samples per pixel (0: none, the fastest on a software renderer; 4 is
    /// smoother and about twice as slow).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=16))]
    pub samples: u32,
}

/// A speed in (0, 1000]: simulated seconds per second of video.
fn speed(s: &str) -> Result<f64, ArgError> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0 && *v <= 1000.0)
        .ok_or_else(|| ArgError::Number {
            value: s.to_owned(),
            expected: "a speed in (0, 1000] (simulated seconds per second of video)",
        })
}

/// `WIDTHxHEIGHT` with both even and at least 2, and at most H.264's largest frame.
pub(crate) fn resolution(s: &str) -> Result<(u32, u32), ArgError> {
    let bad = || ArgError::Number {
        value: s.to_owned(),
        expected: "WIDTHxHEIGHT in pixels, both even, e.g. 640x480 or 1280x720",
    };
    let (w, h) = s.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if w < 2 || h < 2 || w % 2 == 1 || h % 2 == 1 || u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(bad());
    }
    Ok((w, h))
}

/// Why a run folder cannot be rendered (bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum RenderInputError {
    /// A file of the run folder is missing or malformed.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The manifest names a preset that does not exist.
    #[error("{dir}: the manifest names the scene preset {name:?}, which is none of {known}")]
    UnknownPreset {
        /// The run folder.
        dir: PathBuf,
        /// The preset.
        name: String,
        /// The presets there are.
        known: String,
    },
    /// Neither --out nor --frames.
    #[error("give --out FILE.mp4, --frames DIR, or both")]
    NoOutput,
    /// --out is not an .mp4 in an existing folder.
    #[error("--out {0}: expected FILE.mp4 in an existing folder")]
    BadOut(PathBuf),
    /// A camera the scene lacks.
    #[error(transparent)]
    Camera(MovieError),
}

/// `simple render`, validated: the scene built, the run read, the outputs checked.
pub struct RenderInputs {
    /// The run folder.
    pub run_dir: PathBuf,
    /// The scene.
    pub model: Model,
    /// The log (overlay).
    pub log: Vec<crate::execution::LogRow>,
    /// The joint positions.
    pub frames: Vec<crate::execution::QposFrame>,
    /// Size, rate, speed and camera.
    pub settings: MovieSettings,
    /// Where the frames go.
    pub outputs: Outputs,
}

fn bad(e: impl Into<RenderInputError>) -> CliError {
    CliError::bad_input(e.into())
}

/// The scene of a run folder.
pub fn run_model(dir: &Path) -> Result<Model, CliError> {
    match replay::read_run_scene(dir).map_err(bad)? {
        RunScene::Preset(name) => {
            let all = SceneParams::all();
            let Some(params) = all.iter().find(|p| p.name == name) else {
                return Err(bad(RenderInputError::UnknownPreset {
                    dir: dir.to_owned(),
                    name,
                    known: all
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                }));
            };
            Ok(Model::from_xml_str(&params.to_mjcf())?)
        }
        RunScene::File(path) => super::session_args::load_model(&path),
    }
}

impl RenderInputs {
    /// Validates `simple render`'s flags: reads the run folder and checks the outputs, so that
    /// bad input exits 2 before anything is written.
    pub fn new(args: RenderArgs) -> Result<RenderInputs, CliError> {
        if args.out.is_none() && args.frames.is_none() {
            return Err(bad(RenderInputError::NoOutput));
        }
        if let Some(out) = &args.out {
            let is_mp4 = out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("mp4"));
            let folder = super::parent_of(out);
            if !is_mp4 || !folder.is_dir() {
                return Err(bad(RenderInputError::BadOut(out.clone())));
            }
        }
        let model = run_model(&args.run_dir)?;
        let log = replay::read_trajectory_csv(&args.run_dir.join("trajectory.csv")).map_err(bad)?;
        let frames = replay::read_qpos_csv(&args.run_dir.join("qpos.csv"), &model).map_err(bad)?;
        movie::camera(&model, &args.camera).map_err(|e| bad(RenderInputError::Camera(e)))?;
        let (width, height) = args.resolution;
        Ok(RenderInputs {
            run_dir: args.run_dir,
            model,
            log,
            frames,
            settings: MovieSettings {
                width,
                height,
                fps: args.fps,
                speed: args.speed,
                camera: args.camera,
                crf: args.crf,
                samples: args.samples,
            },
            outputs: Outputs {
                video: args.out,
                frames_dir: args.frames,
                still: None,
            },
        })
    }
}

/// `simple render`: replays the run and writes the video and/or the frames.
pub fn render(inputs: RenderInputs) -> Result<String, CliError> {
    let RenderInputs {
        run_dir,
        model,
        log,
        frames,
        settings,
        outputs,
    } = inputs;
    if let Some(dir) = &outputs.frames_dir {
        super::check_writable(dir)?;
    }
    let title = run_dir.file_name().map_or_else(
        || run_dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let segment = Segment {
        model: &model,
        track: replay::QposTrack::new(&model, frames),
        log,
        title,
    };
    let report = movie::render_headless(&[segment], &settings, &outputs).map_err(|e| match e {
        MovieError::NoCamera { .. } => CliError::bad_input(e),
        other => CliError::failure(other),
    })?;
    let mut text = format!(
        "rendered {} frames ({:.1} s of video at {} fps, {}x{}) at {:.1} frames/s on {}\n",
        report.frames,
        report.seconds,
        settings.fps,
        settings.width,
        settings.height,
        report.render_fps,
        report.gl_info
    );
    if let (Some(path), Some(bytes)) = (&outputs.video, report.video_bytes) {
        text.push_str(&format!(
            "wrote {} ({:.2} MB)\n",
            path.display(),
            bytes as f64 / 1e6
        ));
    }
    if let Some(dir) = &outputs.frames_dir {
        text.push_str(&format!(
            "wrote {} PNG frames into {}\n",
            report.frames,
            dir.display()
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions_must_be_even_and_speeds_positive() {
        assert_eq!(resolution("640x480").unwrap(), (640, 480));
        assert_eq!(resolution("1280X720").unwrap(), (1280, 720));
        for s in ["641x480", "640", "0x0", "x480", "-2x4", "100000x100000"] {
            assert!(resolution(s).is_err(), "{s}");
        }
        assert_eq!(speed("2").unwrap(), 2.0);
        for s in ["0", "-1", "nan", "inf"] {
            assert!(speed(s).is_err(), "{s}");
        }
    }
}
