//! An episode's camera video: the run's logged joint positions replayed into MuJoCo's
//! renderer at exactly the episode's frame times (one video frame per data row, so frame k
//! is at `timestamp` k / fps), with no overlay, encoded as H.264 yuv420p with a keyframe
//! every [`VIDEO_GOP`] frames and no B-frames, as lerobot's decoders expect; and the
//! histogram of its pixels, for the normalisation statistics.

use std::path::Path;

use crate::execution::replay::QposTrack;
use crate::execution::QposFrame;
use crate::experiment::movie::{self, MovieError};
use crate::io::lerobot::{ImageHistogram, VIDEO_GOP};
use crate::io::video::{Preset, VideoSettings, VideoWriter};
use crate::mujoco::render::{GlContext, Quality, Renderer};
use crate::mujoco::{Data, Model};

/// How the videos are drawn and encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoSpec {
    /// Frame width and height, pixels (even).
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// Frames per second (the dataset's).
    pub fps: u32,
    /// libx264's constant rate factor.
    pub crf: u8,
}

/// Renders `times` (simulation time, s) of the run whose joint positions are `frames` from
/// `camera` into `path` and returns the histogram of the frames' pixels.
pub fn render_episode(
    ctx: &dyn GlContext,
    model: &Model,
    frames: &[QposFrame],
    times: &[f64],
    camera: &str,
    spec: &VideoSpec,
    path: &Path,
) -> Result<ImageHistogram, MovieError> {
    let _render = crate::io::profile::span(crate::io::profile::Phase::Render);
    let settings = VideoSettings {
        fps: spec.fps,
        crf: spec.crf,
        preset: Preset::Veryfast,
        keyframe_interval: Some(VIDEO_GOP),
        ..VideoSettings::default()
    };
    // ffmpeg first: if it is missing, nothing is rendered in vain.
    let mut writer = VideoWriter::with_settings(path, spec.width, spec.height, &settings)?;
    // No shadows and no anti-aliasing: the fast settings of a software renderer, as the
    // studies' videos.
    let quality = Quality {
        samples: 0,
        shadow_size: None,
    };
    let mut renderer = Renderer::with_quality(ctx, model, spec.width, spec.height, quality)?;
    let cam = movie::camera(model, camera)?;
    let track = QposTrack::new(model, frames.to_vec());
    let mut data = Data::new(model)?;
    let mut histogram = ImageHistogram::default();
    for &t in times {
        track.at(t, data.qpos_mut());
        data.forward()?;
        let frame = renderer.draw(&data, &cam)?.finish()?;
        histogram.add_rgb(&frame.rgb);
        writer.write_frame(&frame)?;
    }
    writer.finish()?;
    Ok(histogram)
}
