//! Videos of runs: the logged joint positions replayed into MuJoCo's renderer, one frame per
//! output instant, with an overlay of what the run was doing (time, phase, and per arm the
//! stiffness and σ as bars and the external force), encoded through Debian's `ffmpeg` or
//! written as PNG frames. `simple render` draws one run folder; the dual-arm studies draw the
//! runs of their trial 0 in sequence (see [`crate::experiment::bimanual::VideoConfig`]).
//!
//! A run is replayed, not re-simulated: the frames are the scene's full `qpos` at the log rate
//! ([`QposTrack`] interpolates between them), so a replay is exactly what was logged and costs
//! only the rendering.

use std::path::PathBuf;

use crate::execution::log::{LogRow, Phase};
use crate::execution::replay::QposTrack;
use crate::io::video::{self, Preset, VideoError, VideoSettings, VideoWriter};
use crate::mujoco::render::{
    Camera, EglContext, Font, FreeCamera, GlContext, Pass, Quality, Rect, RenderError, Renderer,
};
use crate::mujoco::{Data, MjError, Model};
use crate::robot::Side;

/// What can go wrong while making a video.
#[derive(Debug, thiserror::Error)]
pub enum MovieError {
    /// Rendering failed (no OpenGL, a bad size, MuJoCo).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Encoding or writing failed (no ffmpeg, a full disk).
    #[error(transparent)]
    Video(#[from] VideoError),
    /// MuJoCo failed while placing the replayed state.
    #[error(transparent)]
    Engine(#[from] MjError),
    /// A camera the model does not have.
    #[error("the scene has no camera {name:?}; it has {available}")]
    NoCamera {
        /// The camera asked for.
        name: String,
        /// The scene's cameras, and "free".
        available: String,
    },
    /// A folder for PNG frames cannot be made.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
}

/// How a video is drawn and encoded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MovieSettings {
    /// Frame width, pixels (even, for H.264 in yuv420p).
    pub width: u32,
    /// Frame height, pixels (even).
    pub height: u32,
    /// Frames per second of the video.
    pub fps: u32,
    /// Simulated seconds per second of video (2: twice as fast as real time).
    pub speed: f64,
    /// A camera of the scene (`front`, `top`, `side`, `left`, `right` in the generated
    /// scenes), `free` for MuJoCo's default free camera, or a free camera
    /// `free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION` ([`camera`]).
    pub camera: String,
    /// libx264's constant rate factor (23 is its default; higher is smaller).
    pub crf: u8,
    /// Anti-aliasing samples (0: none, the fastest on a software renderer).
    pub samples: u32,
}

impl MovieSettings {
    /// The renderer quality: no shadows (they halve the frame rate on llvmpipe), the samples
    /// asked for.
    fn quality(&self) -> Quality {
        Quality {
            samples: self.samples,
            shadow_size: None,
        }
    }

    /// Output frames for `sim_seconds` of simulation: one at the start, then one every
    /// `speed / fps` simulated seconds up to the end.
    pub fn frame_count(&self, sim_seconds: f64) -> u64 {
        (sim_seconds.max(0.0) / self.speed * f64::from(self.fps) + 1e-9).floor() as u64 + 1
    }
}

/// One replayed run: a scene, its frames and its log, and a title for the overlay.
pub struct Segment<'m> {
    /// The scene the run was made in.
    pub model: &'m Model,
    /// Its joint positions over time.
    pub track: QposTrack,
    /// Its log (both arms interleaved, in time order): phase, stiffness, σ, force.
    pub log: Vec<LogRow>,
    /// What the run is, e.g. "uncorrected execution".
    pub title: String,
}

/// Where the frames go: an MP4, a folder of PNGs, and the frame to keep as a still.
#[derive(Debug, Default)]
pub struct Outputs {
    /// The MP4 to write.
    pub video: Option<PathBuf>,
    /// A folder for `frame_00000.png`, ... (created if missing).
    pub frames_dir: Option<PathBuf>,
    /// A PNG of one frame: the middle of the last segment.
    pub still: Option<PathBuf>,
}

/// What a rendering made.
#[derive(Debug, Clone, PartialEq)]
pub struct MovieReport {
    /// Frames rendered.
    pub frames: u64,
    /// Seconds of video.
    pub seconds: f64,
    /// Frames rendered per second of wall-clock time (render and encode together).
    pub render_fps: f64,
    /// Size of the MP4, bytes.
    pub video_bytes: Option<u64>,
    /// The OpenGL renderer.
    pub gl_info: String,
}

/// The camera named `name` in `model`; "free" for MuJoCo's default free camera; or
/// "free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION" for a free camera looking at (LX, LY, LZ)
/// (world frame, m) from DISTANCE m away, azimuth and elevation in degrees (MuJoCo's
/// `mjvCamera` conventions, negative elevation looking down).
pub fn camera(model: &Model, name: &str) -> Result<Camera, MovieError> {
    if name == "free" {
        return Ok(Camera::Free(FreeCamera::of_model(model)));
    }
    if let Some(spec) = name.strip_prefix("free:") {
        let v: Vec<f64> = spec
            .split(',')
            .filter_map(|t| t.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .collect();
        if let [lx, ly, lz, distance, azimuth_deg, elevation_deg] = v[..] {
            if distance > 0.0 {
                return Ok(Camera::Free(FreeCamera {
                    lookat: [lx, ly, lz],
                    distance,
                    azimuth_deg,
                    elevation_deg,
                }));
            }
        }
        return Err(MovieError::NoCamera {
            name: name.to_owned(),
            available: "free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION with six finite numbers and \
                        a positive distance"
                .to_owned(),
        });
    }
    model.camera(name).map(Camera::Fixed).map_err(|_| {
        let mut names: Vec<&str> = model
            .names(crate::mujoco::ObjKind::Camera)
            .into_iter()
            .map(|(_, n)| n)
            .collect();
        names.push("free");
        MovieError::NoCamera {
            name: name.to_owned(),
            available: names.join(", "),
        }
    })
}

/// Renders `segments` in sequence with a headless OpenGL context made here (EGL).
pub fn render_headless(
    segments: &[Segment<'_>],
    settings: &MovieSettings,
    outputs: &Outputs,
) -> Result<MovieReport, MovieError> {
    let ctx = EglContext::new()?;
    render(&ctx, segments, settings, outputs)
}

/// Renders `segments` in sequence into `outputs`, with the context `ctx`.
pub fn render(
    ctx: &dyn GlContext,
    segments: &[Segment<'_>],
    settings: &MovieSettings,
    outputs: &Outputs,
) -> Result<MovieReport, MovieError> {
    let _render = crate::io::profile::span(crate::io::profile::Phase::Render);
    let start = std::time::Instant::now();
    // ffmpeg first: if it is missing, nothing is rendered in vain.
    let mut writer = match &outputs.video {
        Some(path) => Some(VideoWriter::with_settings(
            path,
            settings.width,
            settings.height,
            &VideoSettings {
                fps: settings.fps,
                crf: settings.crf,
                preset: Preset::Veryfast,
                ..VideoSettings::default()
            },
        )?),
        None => None,
    };
    if let Some(dir) = &outputs.frames_dir {
        std::fs::create_dir_all(dir).map_err(|source| MovieError::Io {
            path: dir.clone(),
            source,
        })?;
    }
    let k_max = segments
        .iter()
        .flat_map(|s| &s.log)
        .map(|r| r.k_lin_n_per_m)
        .fold(1.0f64, f64::max);
    let mut frames = 0u64;
    let mut gl_info = String::new();
    let last = segments.len().saturating_sub(1);
    for (n, seg) in segments.iter().enumerate() {
        let mut renderer = Renderer::with_quality(
            ctx,
            seg.model,
            settings.width,
            settings.height,
            settings.quality(),
        )?;
        gl_info = renderer.gl_info().to_owned();
        let cam = camera(seg.model, &settings.camera)?;
        let mut data = Data::new(seg.model)?;
        let arms = split_by_arm(&seg.log);
        let (t0, t1) = seg.track.span();
        let count = settings.frame_count(t1 - t0);
        let still_at = (n == last).then_some(count / 2);
        for k in 0..count {
            let t = t0 + k as f64 * settings.speed / f64::from(settings.fps);
            seg.track.at(t, data.qpos_mut());
            data.forward()?;
            let mut pass = renderer.draw(&data, &cam)?;
            draw_run_overlay(&mut pass, &seg.title, t - t0, &arms, t, k_max)?;
            let frame = pass.finish()?;
            if let Some(w) = writer.as_mut() {
                w.write_frame(&frame)?;
            }
            if let Some(dir) = &outputs.frames_dir {
                video::write_png(&dir.join(format!("frame_{frames:05}.png")), &frame)?;
            }
            if still_at == Some(k) {
                if let Some(p) = &outputs.still {
                    video::write_png(p, &frame)?;
                }
            }
            frames += 1;
        }
    }
    let video_bytes = match (writer, &outputs.video) {
        (Some(w), Some(path)) => {
            w.finish()?;
            std::fs::metadata(path).ok().map(|m| m.len())
        }
        _ => None,
    };
    let secs = start.elapsed().as_secs_f64();
    Ok(MovieReport {
        frames,
        seconds: frames as f64 / f64::from(settings.fps),
        render_fps: frames as f64 / secs.max(1e-9),
        video_bytes,
        gl_info,
    })
}

/// The rows of each arm (left, right), in time order.
fn split_by_arm(log: &[LogRow]) -> [Vec<LogRow>; 2] {
    Side::BOTH.map(|s| log.iter().filter(|r| r.arm == s).copied().collect())
}

/// The last row at or before `t` (the first row before the log starts).
fn row_at(rows: &[LogRow], t: f64) -> Option<&LogRow> {
    let k = rows.partition_point(|r| r.t_s <= t + 1e-9);
    rows.get(k.saturating_sub(1))
}

/// What the gauges of one arm show.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmGauges {
    /// "left" or "right", and anything to add (e.g. "(selected)").
    pub label: String,
    /// The mean principal translational stiffness in effect, N/m.
    pub k_lin_n_per_m: f64,
    /// Full scale of the stiffness bar, N/m.
    pub k_max_n_per_m: f64,
    /// σ of the policy (None: taught, or no policy).
    pub sigma: Option<f64>,
    /// Norm of the external force on the end-effector, N.
    pub f_ext_n: f64,
    /// More lines under the bars (time belief, gripper, ...).
    pub extra: Vec<String>,
}

/// Full scale of the force bar, N: the simulated hand's force limit is 50 N, and the paper's
/// safety limit on the attractor force (eq. 14) is 30 N.
pub const FORCE_FULL_SCALE_N: f64 = 50.0;

const BAR_BACK: [f32; 4] = [0.0, 0.0, 0.0, 0.55];
const K_COLOUR: [f32; 4] = [0.25, 0.6, 1.0, 0.9];
const SIGMA_COLOUR: [f32; 4] = [1.0, 0.7, 0.2, 0.9];
const FORCE_COLOUR: [f32; 4] = [1.0, 0.35, 0.3, 0.9];
const WHITE: [f32; 3] = [1.0, 1.0, 1.0];

/// Height of a gauge panel with `extra` lines, pixels.
fn gauges_height(line: u32, pad: u32, extra: usize) -> u32 {
    (4 + extra as u32) * (line + pad) + pad
}

/// Draws one arm's gauges in a panel whose top-left corner is (x, y), `width` pixels wide:
/// the label, then three labelled bars (stiffness, σ, force) and the extra lines. Returns the
/// panel's height.
pub fn draw_arm_gauges(
    pass: &mut Pass<'_, '_>,
    x: i32,
    y: i32,
    width: u32,
    g: &ArmGauges,
) -> Result<u32, RenderError> {
    let line = pass.text_height(Font::Normal).max(8);
    let pad = (line / 6).max(2);
    let height = gauges_height(line, pad, g.extra.len());
    pass.rect(
        Rect {
            x,
            y,
            width,
            height,
        },
        BAR_BACK,
    )?;
    let text_x = x + pad as i32;
    let mut row_y = y + pad as i32;
    pass.text(Font::Shadow, &g.label, text_x, row_y, WHITE)?;
    row_y += (line + pad) as i32;
    let label_w = pass.text_width(Font::Normal, "sigma 0.00 ") + pad;
    let bar_x = text_x + label_w as i32;
    let bar_w = width.saturating_sub(label_w + 3 * pad);
    let bars: [(String, Option<f64>, [f32; 4]); 3] = [
        (
            format!("K {:.0}", g.k_lin_n_per_m),
            Some(g.k_lin_n_per_m / g.k_max_n_per_m.max(1e-9)),
            K_COLOUR,
        ),
        (
            g.sigma
                .map_or_else(|| "sigma -".to_owned(), |s| format!("sigma {s:.2}")),
            g.sigma,
            SIGMA_COLOUR,
        ),
        (
            format!("F {:.1} N", g.f_ext_n),
            Some(g.f_ext_n / FORCE_FULL_SCALE_N),
            FORCE_COLOUR,
        ),
    ];
    for (text, fill, colour) in bars {
        pass.text(Font::Normal, &text, text_x, row_y, WHITE)?;
        let bar = Rect {
            x: bar_x,
            y: row_y + (pad / 2) as i32,
            width: bar_w,
            height: line.saturating_sub(pad),
        };
        pass.rect(bar, [1.0, 1.0, 1.0, 0.15])?;
        if let Some(f) = fill {
            let w = (f.clamp(0.0, 1.0) * f64::from(bar_w)).round() as u32;
            pass.rect(Rect { width: w, ..bar }, colour)?;
        }
        row_y += (line + pad) as i32;
    }
    for text in &g.extra {
        pass.text(Font::Normal, text, text_x, row_y, WHITE)?;
        row_y += (line + pad) as i32;
    }
    Ok(height)
}

/// The overlay of a replayed run: the title, the time and phase at the top left, and each
/// arm's gauges along the bottom (left arm on the left).
fn draw_run_overlay(
    pass: &mut Pass<'_, '_>,
    title: &str,
    elapsed_s: f64,
    arms: &[Vec<LogRow>; 2],
    t: f64,
    k_max: f64,
) -> Result<(), RenderError> {
    let (w, h) = (pass.width(), pass.height());
    let line = pass.text_height(Font::Normal).max(8);
    let pad = (line / 6).max(2);
    let phase = arms
        .iter()
        .find_map(|rows| row_at(rows, t))
        .map_or("-", |r| match r.phase {
            Phase::Approach => "approach",
            Phase::Execute => "execute",
        });
    let header = format!("t = {elapsed_s:5.1} s   phase: {phase}");
    let header_w = pass
        .text_width(Font::Normal, title)
        .max(pass.text_width(Font::Normal, &header))
        + 2 * pad;
    pass.rect(
        Rect {
            x: 0,
            y: 0,
            width: header_w,
            height: 2 * (line + pad) + pad,
        },
        BAR_BACK,
    )?;
    pass.text(Font::Shadow, title, pad as i32, pad as i32, WHITE)?;
    pass.text(
        Font::Normal,
        &header,
        pad as i32,
        (2 * pad + line) as i32,
        WHITE,
    )?;
    let panel_w = (w / 3).max(120).min(w / 2);
    for (i, side) in Side::BOTH.iter().enumerate() {
        let Some(r) = row_at(&arms[i], t) else {
            continue;
        };
        let g = ArmGauges {
            label: side.name().to_owned(),
            k_lin_n_per_m: r.k_lin_n_per_m,
            k_max_n_per_m: k_max,
            sigma: r.sigma,
            f_ext_n: r.f_ext_n,
            extra: Vec::new(),
        };
        let panel_h = gauges_height(line, pad, 0);
        let x = if i == 0 { 0 } else { (w - panel_w) as i32 };
        draw_arm_gauges(pass, x, (h.saturating_sub(panel_h)) as i32, panel_w, &g)?;
    }
    Ok(())
}
