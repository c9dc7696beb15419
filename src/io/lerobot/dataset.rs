//! The dataset as typed columns, the format's constants and its file layout.

use std::path::PathBuf;

/// The format version written: every lerobot from 0.4.0 reads v3.0 (and refuses v2.x).
pub const CODEBASE_VERSION: &str = "v3.0";
/// Files per chunk folder (lerobot's default).
pub const CHUNKS_SIZE: usize = 1000;
/// A data file is closed and the next begun once it exceeds this many MB (lerobot's default).
pub const DATA_FILE_MB: usize = 100;
/// The largest video file lerobot starts a new one after, MB (recorded in info.json; ours
/// hold one episode each).
pub const VIDEO_FILE_MB: usize = 200;
/// The keyframe interval of the videos (lerobot's default `g`): random access within two
/// frames.
pub const VIDEO_GOP: u32 = 2;

/// What can go wrong while writing a dataset.
#[derive(Debug, thiserror::Error)]
pub enum LerobotError {
    /// A file-system failure.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// The Parquet or Arrow library refused the data.
    #[error("writing {path}: {message}")]
    Parquet {
        /// The file being written.
        path: PathBuf,
        /// The library's message.
        message: String,
    },
    /// The columns do not make a dataset (a bug of the caller, or a feature name with `/`).
    #[error("invalid dataset: {0}")]
    Invalid(String),
}

/// A feature's element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `float32`.
    Float32,
    /// `bool`.
    Bool,
    /// `int64`.
    Int64,
}

impl Dtype {
    /// The name in `info.json`.
    pub fn name(self) -> &'static str {
        match self {
            Dtype::Float32 => "float32",
            Dtype::Bool => "bool",
            Dtype::Int64 => "int64",
        }
    }
}

/// A feature's values for every frame of the dataset, row after row (`len` values per row).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// float32 values.
    F32(Vec<f32>),
    /// Booleans.
    Bool(Vec<bool>),
    /// int64 values.
    I64(Vec<i64>),
}

impl Values {
    /// The element type.
    pub fn dtype(&self) -> Dtype {
        match self {
            Values::F32(_) => Dtype::Float32,
            Values::Bool(_) => Dtype::Bool,
            Values::I64(_) => Dtype::Int64,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::F32(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::I64(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as f64 (booleans as 0 and 1), for the statistics.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Values::F32(v) => f64::from(v[i]),
            Values::Bool(v) => f64::from(u8::from(v[i])),
            Values::I64(v) => v[i] as f64,
        }
    }
}

/// One non-video feature: a column of the data file and an entry of `info.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The feature's key, e.g. `observation.state`.
    pub key: String,
    /// The names of its entries (shape `[len]`), or None.
    pub names: Option<Vec<String>>,
    /// Entries per frame; 1 is stored as a scalar column, more as a fixed-size list.
    pub len: usize,
    /// Its values, `len` per frame.
    pub values: Values,
}

/// One episode: its frames (consecutive in the columns) and its task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Episode {
    /// Frames.
    pub length: usize,
    /// Index into [`Dataset::tasks`].
    pub task_index: usize,
}

/// A video feature whose files the caller has written, one per episode at [`video_file`].
#[derive(Debug, Clone, PartialEq)]
pub struct Video {
    /// The feature's key, `observation.images.<camera>`.
    pub key: String,
    /// Frame width and height, pixels.
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// libx264's constant rate factor it was encoded with.
    pub crf: u8,
    /// Per episode, the histogram of its frames' RGB values.
    pub histograms: Vec<ImageHistogram>,
}

/// Everything a dataset holds besides its videos' pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Frames per second (an integer, as lerobot requires).
    pub fps: u32,
    /// `robot_type` in info.json.
    pub robot_type: String,
    /// The task strings; a task's index is its position.
    pub tasks: Vec<String>,
    /// The episodes, in order.
    pub episodes: Vec<Episode>,
    /// The non-video features (the default index columns are added by [`write()`](super::write())).
    pub columns: Vec<Column>,
    /// The video features.
    pub videos: Vec<Video>,
}

impl Dataset {
    /// Frames in all.
    pub fn total_frames(&self) -> usize {
        self.episodes.iter().map(|e| e.length).sum()
    }

    /// Checks that the columns make a dataset: each holds `len` values per frame, names (if
    /// any) match `len`, keys are unique and have no `/`, values are finite, tasks exist.
    pub fn check(&self) -> Result<(), LerobotError> {
        let bad = |m: String| Err(LerobotError::Invalid(m));
        if self.fps == 0 {
            return bad("fps must be positive".into());
        }
        let rows = self.total_frames();
        let mut keys: Vec<&str> = Vec::new();
        for c in &self.columns {
            keys.push(&c.key);
            if c.len == 0 || c.values.len() != rows * c.len {
                return bad(format!(
                    "{} has {} values for {rows} frames of {}",
                    c.key,
                    c.values.len(),
                    c.len
                ));
            }
            if c.names.as_ref().is_some_and(|n| n.len() != c.len) {
                return bad(format!("{} has names for another shape", c.key));
            }
            if let Values::F32(v) = &c.values {
                if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                    return bad(format!("{} has a non-finite value at {k}", c.key));
                }
            }
        }
        for v in &self.videos {
            keys.push(&v.key);
            if v.histograms.len() != self.episodes.len() {
                return bad(format!("{} lacks an episode's frames", v.key));
            }
        }
        keys.extend(DEFAULT_KEYS);
        for (i, k) in keys.iter().enumerate() {
            if k.is_empty() || k.contains('/') || keys[..i].contains(k) {
                return bad(format!("feature key {k:?} is empty, repeated or has a '/'"));
            }
        }
        if let Some(e) = self
            .episodes
            .iter()
            .find(|e| e.task_index >= self.tasks.len())
        {
            return bad(format!("task index {} has no task", e.task_index));
        }
        Ok(())
    }
}

/// `data/chunk-CCC/file-FFF.parquet` of data file `n` (0, 1, …).
pub fn data_file(n: usize) -> String {
    format!(
        "data/chunk-{:03}/file-{:03}.parquet",
        n / CHUNKS_SIZE,
        n % CHUNKS_SIZE
    )
}

/// `videos/<key>/chunk-CCC/file-FFF.mp4`: episode `episode`'s video of feature `key` (one
/// file per episode, starting at t = 0).
pub fn video_file(key: &str, episode: usize) -> String {
    format!(
        "videos/{key}/chunk-{:03}/file-{:03}.mp4",
        episode / CHUNKS_SIZE,
        episode % CHUNKS_SIZE
    )
}

/// The index columns every dataset has (lerobot's `DEFAULT_FEATURES`), after the features.
pub const DEFAULT_KEYS: [&str; 5] = [
    "timestamp",
    "frame_index",
    "episode_index",
    "index",
    "task_index",
];

/// Counts of each 8-bit value per colour channel over some frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageHistogram {
    /// Per channel (R, G, B), how many pixels had each value.
    pub counts: [[u64; 256]; 3],
    /// Frames added.
    pub frames: u64,
}

impl Default for ImageHistogram {
    fn default() -> ImageHistogram {
        ImageHistogram {
            counts: [[0; 256]; 3],
            frames: 0,
        }
    }
}

impl ImageHistogram {
    /// Adds one frame of RGB24 pixels.
    pub fn add_rgb(&mut self, rgb: &[u8]) {
        for px in rgb.chunks_exact(3) {
            for (count, &v) in self.counts.iter_mut().zip(px) {
                count[usize::from(v)] += 1;
            }
        }
        self.frames += 1;
    }

    /// Adds another histogram's frames.
    pub fn merge(&mut self, other: &ImageHistogram) {
        for c in 0..3 {
            for v in 0..256 {
                self.counts[c][v] += other.counts[c][v];
            }
        }
        self.frames += other.frames;
    }
}
