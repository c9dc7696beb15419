//! Writing rendered frames to files: H.264 MP4 video through Debian's `ffmpeg`, and PNG stills.
//!
//! Both write into a hidden temporary file beside the target and rename it into place only once
//! it is complete, so an interrupted or failed encode never leaves a half-written file under the
//! final name (a killed process may leave the hidden temporary file, never a truncated video).
//!
//! Video frames are piped to `ffmpeg` as raw RGB24 on its standard input and encoded with
//! libx264 into yuv420p, the pixel format every player decodes. yuv420p stores colour at half
//! resolution in both directions, so libx264 needs an even width and height.

use std::ffi::{OsStr, OsString};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;

use crate::mujoco::render::Frame;

/// The Debian package that provides `ffmpeg` (with libx264) and `ffprobe`.
pub const FFMPEG_PACKAGE: &str = "ffmpeg";

/// How much of ffmpeg's standard error is kept for an error message, bytes.
const STDERR_TAIL_BYTES: usize = 2048;

/// What can go wrong while writing frames.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The encoder program does not exist.
    #[error(
        "cannot run `{program}`: it is not installed; install Debian's {FFMPEG_PACKAGE} package \
         (sudo apt-get install -y {FFMPEG_PACKAGE}, or ./scripts/setup)"
    )]
    FfmpegMissing {
        /// The program that was looked for (a name in PATH, or a path).
        program: String,
    },
    /// ffmpeg exited with an error, or stopped reading frames.
    #[error("ffmpeg failed ({status}) while writing {path}: {stderr_tail}")]
    FfmpegFailed {
        /// The video being written.
        path: PathBuf,
        /// ffmpeg's exit status, or "stopped" if it stopped reading its input.
        status: String,
        /// The end of what ffmpeg printed on its standard error (at most 2 kB).
        stderr_tail: String,
    },
    /// A frame of another size than the video's.
    #[error("frame is {got_width}×{got_height} but the video is {width}×{height}")]
    FrameSize {
        /// The video's width, pixels.
        width: u32,
        /// The video's height, pixels.
        height: u32,
        /// The frame's width, pixels.
        got_width: u32,
        /// The frame's height, pixels.
        got_height: u32,
    },
    /// A video size or frame rate libx264 in yuv420p cannot take.
    #[error("invalid video settings: {reason}")]
    Settings {
        /// Which setting, and the range it must be in.
        reason: String,
    },
    /// A file-system failure on `path`.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("cannot encode a PNG: {message}")]
    Png {
        /// The encoder's message.
        message: String,
    },
}

/// libx264's speed/compression trade-off (`-preset`): slower presets make smaller files of
/// the same quality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// libx264's fastest preset: the largest files.
    Ultrafast,
    /// Much faster than `Medium` and a little larger: [`VideoSettings::default`].
    Veryfast,
    /// Between `Veryfast` and `Medium`.
    Fast,
    /// libx264's own default.
    Medium,
    /// Slower than `Medium`, for slightly smaller files.
    Slow,
}

impl Preset {
    fn name(self) -> &'static str {
        match self {
            Preset::Ultrafast => "ultrafast",
            Preset::Veryfast => "veryfast",
            Preset::Fast => "fast",
            Preset::Medium => "medium",
            Preset::Slow => "slow",
        }
    }
}

/// How a video is encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoSettings {
    /// Frames per second, 1–240.
    pub fps: u32,
    /// libx264's constant rate factor, 0 (lossless) to 51; 23 is its default, and lower is
    /// better quality.
    pub crf: u8,
    /// libx264's speed/size trade-off.
    pub preset: Preset,
    /// A keyframe every this many frames and no B-frames (`-g N -bf 0`, so that every
    /// frame's presentation and decoding times agree): random access for datasets (LeRobot
    /// uses 2). None: libx264's defaults, the smallest files for watching.
    pub keyframe_interval: Option<u32>,
    /// The ffmpeg executable: a name looked up in PATH, or a path.
    pub ffmpeg: OsString,
}

impl Default for VideoSettings {
    fn default() -> VideoSettings {
        VideoSettings {
            fps: 30,
            crf: 23,
            preset: Preset::Veryfast,
            keyframe_interval: None,
            ffmpeg: OsString::from("ffmpeg"),
        }
    }
}

/// The hidden temporary file beside `path` that a writer fills before renaming it to `path`.
/// Unique per process and writer, so that parallel writers never share one.
fn temporary_path(path: &Path) -> Result<PathBuf, VideoError> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| VideoError::Io {
        path: path.to_owned(),
        source: std::io::Error::other("the path has no file name"),
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(VideoError::Io {
            path: dir.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "the output folder does not exist",
            ),
        });
    }
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    Ok(dir.join(format!(
        ".{}.tmp-{}-{n}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// An H.264 MP4 being written by an `ffmpeg` child process. Frames go in with
/// [`VideoWriter::write_frame`]; [`VideoWriter::finish`] completes the file. Dropping the writer
/// without finishing stops ffmpeg and deletes the partial file.
#[derive(Debug)]
pub struct VideoWriter {
    child: Child,
    stdin: Option<ChildStdin>,
    stderr: Option<JoinHandle<Vec<u8>>>,
    tmp: PathBuf,
    path: PathBuf,
    width: u32,
    height: u32,
    frames: u64,
    finished: bool,
}

impl VideoWriter {
    /// Starts a `width × height` video at `fps` frames per second with the default settings.
    pub fn create(path: &Path, width: u32, height: u32, fps: u32) -> Result<Self, VideoError> {
        let settings = VideoSettings {
            fps,
            ..VideoSettings::default()
        };
        VideoWriter::with_settings(path, width, height, &settings)
    }

    /// Starts a video with the given settings. Only `.mp4` files are written.
    pub fn with_settings(
        path: &Path,
        width: u32,
        height: u32,
        settings: &VideoSettings,
    ) -> Result<Self, VideoError> {
        let bad = |reason: String| Err(VideoError::Settings { reason });
        if width == 0 || height == 0 || width % 2 == 1 || height % 2 == 1 {
            return bad(format!(
                "H.264 in yuv420p needs an even, non-zero width and height, got {width}×{height}"
            ));
        }
        if !(1..=240).contains(&settings.fps) {
            return bad(format!("frame rate {} is not in 1–240", settings.fps));
        }
        if settings.crf > 51 {
            return bad(format!("crf {} is not in libx264's 0–51", settings.crf));
        }
        let is_mp4 = path
            .extension()
            .and_then(OsStr::to_str)
            .is_some_and(|e| e.eq_ignore_ascii_case("mp4"));
        if !is_mp4 {
            return bad(format!("{} does not end in .mp4", path.display()));
        }
        if settings.keyframe_interval == Some(0) {
            return bad("the keyframe interval must be at least 1 frame".to_owned());
        }
        let tmp = temporary_path(path)?;
        let gop: Vec<String> = settings
            .keyframe_interval
            .map(|g| vec!["-g".into(), g.to_string(), "-bf".into(), "0".into()])
            .unwrap_or_default();
        let mut child = Command::new(&settings.ffmpeg)
            .args(["-hide_banner", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .arg("-s")
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(settings.fps.to_string())
            .args(["-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
            .args(["-preset", settings.preset.name()])
            .arg("-crf")
            .arg(settings.crf.to_string())
            .args(&gop)
            // The container is named explicitly: the temporary file has no .mp4 extension.
            .args(["-f", "mp4"])
            .arg(&tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => VideoError::FfmpegMissing {
                    program: settings.ffmpeg.to_string_lossy().into_owned(),
                },
                _ => VideoError::Io {
                    path: PathBuf::from(&settings.ffmpeg),
                    source: e,
                },
            })?;
        let stdin = child.stdin.take();
        // ffmpeg's standard error is drained on a thread: a full pipe would block it, and with
        // it our writes to its input.
        let stderr = child.stderr.take().map(|mut err| {
            std::thread::spawn(move || {
                let mut tail = Vec::new();
                let mut buf = [0u8; 4096];
                while let Ok(n) = err.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    tail.extend_from_slice(&buf[..n]);
                    if tail.len() > STDERR_TAIL_BYTES {
                        tail.drain(..tail.len() - STDERR_TAIL_BYTES);
                    }
                }
                tail
            })
        });
        Ok(VideoWriter {
            child,
            stdin,
            stderr,
            tmp,
            path: path.to_owned(),
            width,
            height,
            frames: 0,
            finished: false,
        })
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Appends a frame, which must have the video's size.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), VideoError> {
        if (frame.width, frame.height) != (self.width, self.height) {
            return Err(VideoError::FrameSize {
                width: self.width,
                height: self.height,
                got_width: frame.width,
                got_height: frame.height,
            });
        }
        self.write_rgb(&frame.rgb)
    }

    /// Appends a frame given as `3 · width · height` RGB bytes, rows from the top.
    pub fn write_rgb(&mut self, rgb: &[u8]) -> Result<(), VideoError> {
        let expected = 3 * self.width as usize * self.height as usize;
        if rgb.len() != expected {
            return Err(VideoError::Settings {
                reason: format!("a frame has {} bytes, expected {expected}", rgb.len()),
            });
        }
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(self.failure(None));
        };
        if stdin.write_all(rgb).is_err() {
            // ffmpeg stopped reading (it failed): its exit status and message say why.
            self.stdin = None;
            let status = self.child.wait().ok();
            return Err(self.failure(status));
        }
        self.frames += 1;
        Ok(())
    }

    /// The error for a failed ffmpeg, with the end of what it printed.
    fn failure(&mut self, status: Option<ExitStatus>) -> VideoError {
        let tail = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .map(|t| String::from_utf8_lossy(&t).trim().to_owned())
            .unwrap_or_default();
        VideoError::FfmpegFailed {
            path: self.path.clone(),
            status: status.map_or_else(|| "stopped".to_owned(), |s| s.to_string()),
            stderr_tail: if tail.is_empty() {
                "(it printed nothing)".to_owned()
            } else {
                tail
            },
        }
    }

    /// Ends the stream, waits for ffmpeg, and moves the finished video to its path. Returns the
    /// number of frames written.
    pub fn finish(mut self) -> Result<u64, VideoError> {
        drop(self.stdin.take());
        let status = self.child.wait().map_err(|e| VideoError::Io {
            path: self.path.clone(),
            source: e,
        })?;
        if !status.success() {
            return Err(self.failure(Some(status)));
        }
        if let Some(h) = self.stderr.take() {
            let _ = h.join();
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|e| VideoError::Io {
            path: self.path.clone(),
            source: e,
        })?;
        self.finished = true;
        Ok(self.frames)
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        // Not finished (an error, or the caller gave up): stop ffmpeg and delete its output.
        drop(self.stdin.take());
        let _ = self.child.kill();
        let _ = self.child.wait();
        if let Some(h) = self.stderr.take() {
            let _ = h.join();
        }
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// The frame as PNG bytes (8-bit RGB).
pub fn png_bytes(frame: &Frame) -> Result<Vec<u8>, VideoError> {
    let expected = 3 * frame.width as usize * frame.height as usize;
    if frame.rgb.len() != expected {
        return Err(VideoError::Png {
            message: format!(
                "the frame has {} bytes, expected {expected}",
                frame.rgb.len()
            ),
        });
    }
    let png_error = |e: png::EncodingError| VideoError::Png {
        message: e.to_string(),
    };
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, frame.width, frame.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&frame.rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    Ok(out)
}

/// Writes the frame as a PNG file, atomically (temporary file, then rename).
pub fn write_png(path: &Path, frame: &Frame) -> Result<(), VideoError> {
    let bytes = png_bytes(frame)?;
    crate::io::write_atomic(path, &bytes).map_err(|e| VideoError::Io {
        path: e.path,
        source: e.source,
    })
}
