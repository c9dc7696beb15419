//! The dataset's Parquet files, through apache arrow-rs: the frames (`data/…`, one row group
//! per episode), `meta/tasks.parquet` (with pandas' index metadata) and the episodes table
//! (`meta/episodes/…`, one row per episode: offsets, files, per-episode statistics). Each
//! file is built in memory, its writer closed (which writes the footer), and written
//! atomically.

use std::path::Path;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, Int64Builder, ListBuilder, StringBuilder};
use arrow_array::{
    ArrayRef, BooleanArray, FixedSizeListArray, Float32Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::{Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, Encoding};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::schema::types::ColumnPath;

use super::dataset::{
    data_file, video_file, Column, Dataset, LerobotError, Values, CHUNKS_SIZE, DATA_FILE_MB,
};
use super::stats::{Stats, STAT_NAMES};

/// The dataset's columns followed by the default ones: `timestamp` = frame_index / fps as
/// float32, `frame_index` from 0 in each episode, `episode_index`, `index` (the row number)
/// and `task_index`.
pub(super) fn with_defaults(ds: &Dataset) -> Vec<Column> {
    let rows = ds.total_frames();
    let (mut ts, mut frame, mut episode, mut task) = (
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
        Vec::with_capacity(rows),
    );
    for (e, ep) in ds.episodes.iter().enumerate() {
        for k in 0..ep.length {
            ts.push((k as f64 / f64::from(ds.fps)) as f32);
            frame.push(k as i64);
            episode.push(e as i64);
            task.push(ep.task_index as i64);
        }
    }
    let scalar = |key: &str, values| Column {
        key: key.to_owned(),
        names: None,
        len: 1,
        values,
    };
    let mut all = ds.columns.clone();
    all.push(scalar("timestamp", Values::F32(ts)));
    all.push(scalar("frame_index", Values::I64(frame)));
    all.push(scalar("episode_index", Values::I64(episode)));
    all.push(scalar("index", Values::I64((0..rows as i64).collect())));
    all.push(scalar("task_index", Values::I64(task)));
    all
}

/// The Arrow array of a column: a scalar column for one entry per frame, else a fixed-size
/// list (child field `item`, no nulls).
fn array(c: &Column) -> ArrayRef {
    let flat: ArrayRef = match &c.values {
        Values::F32(v) => Arc::new(Float32Array::from(v.clone())),
        Values::Bool(v) => Arc::new(BooleanArray::from(v.clone())),
        Values::I64(v) => Arc::new(Int64Array::from(v.clone())),
    };
    if c.len == 1 {
        return flat;
    }
    let item = Arc::new(Field::new_list_field(flat.data_type().clone(), true));
    Arc::new(FixedSizeListArray::new(item, c.len as i32, flat, None))
}

/// A record batch of named arrays (every field nullable, as lerobot's own files are; none
/// holds a null).
fn batch(
    path: &Path,
    columns: Vec<(String, ArrayRef)>,
    schema_meta: Option<(&str, &str)>,
) -> Result<RecordBatch, LerobotError> {
    let fields: Vec<Field> = columns
        .iter()
        .map(|(k, a)| Field::new(k, a.data_type().clone(), true))
        .collect();
    let mut schema = Schema::new(fields);
    if let Some((k, v)) = schema_meta {
        schema = schema.with_metadata(std::collections::HashMap::from([(
            k.to_owned(),
            v.to_owned(),
        )]));
    }
    RecordBatch::try_new(
        Arc::new(schema),
        columns.into_iter().map(|(_, a)| a).collect(),
    )
    .map_err(|e| parquet_error(path, e))
}

fn parquet_error(path: &Path, e: impl std::fmt::Display) -> LerobotError {
    LerobotError::Parquet {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Snappy, row groups only where we flush, `kv` in the footer. No dictionaries: the floats
/// are nearly all distinct, and a dictionary of them plus its indices is larger than the
/// values (a fifth of the file, measured on crate_sync's executions); the int64 columns
/// (indices that count up) delta-encoded; statistics per column chunk only. Every Parquet
/// reader (pyarrow, which lerobot uses) reads these encodings.
fn properties(kv: Option<KeyValue>, b: &RecordBatch) -> WriterProperties {
    let mut p = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(None)
        .set_max_row_group_bytes(None)
        .set_dictionary_enabled(false)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_created_by(format!("simple-bimanual {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(kv.map(|k| vec![k]));
    for f in b.schema().fields() {
        if f.data_type() == &arrow_schema::DataType::Int64 {
            let path = ColumnPath::new(vec![f.name().clone()]);
            p = p.set_column_encoding(path, Encoding::DELTA_BINARY_PACKED);
        }
    }
    p.build()
}

/// A Parquet file being built in memory.
struct File {
    path: std::path::PathBuf,
    writer: ArrowWriter<Vec<u8>>,
}

impl File {
    fn new(
        path: std::path::PathBuf,
        b: &RecordBatch,
        kv: Option<KeyValue>,
    ) -> Result<File, LerobotError> {
        let writer = ArrowWriter::try_new(Vec::new(), b.schema(), Some(properties(kv, b)))
            .map_err(|e| parquet_error(&path, e))?;
        Ok(File { path, writer })
    }

    /// Writes `b` as one row group.
    fn row_group(&mut self, b: &RecordBatch) -> Result<(), LerobotError> {
        self.writer
            .write(b)
            .map_err(|e| parquet_error(&self.path, e))?;
        self.writer
            .flush()
            .map_err(|e| parquet_error(&self.path, e))
    }

    /// Closes the writer (`into_inner` writes the footer) and writes the file atomically
    /// under `dir`.
    fn close(self, dir: &Path) -> Result<(), LerobotError> {
        let path = self.path;
        let bytes = self
            .writer
            .into_inner()
            .map_err(|e| parquet_error(&path, e))?;
        write(dir, &path, &bytes)
    }
}

/// Writes `bytes` to `dir/rel` atomically, making its folder.
fn write(dir: &Path, rel: &Path, bytes: &[u8]) -> Result<(), LerobotError> {
    let path = dir.join(rel);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| crate::io::IoError::new(parent, e))?;
    }
    Ok(crate::io::write_atomic(&path, bytes)?)
}

/// Where each episode's frames went.
pub(super) struct Layout {
    /// Data files written.
    pub files: usize,
    /// Per episode, its data file's number (see [`data_file`]).
    pub episode_file: Vec<usize>,
}

/// Writes the frames: one row group per episode, a new file once one passes
/// [`DATA_FILE_MB`].
pub(super) fn write_data(dir: &Path, ds: &Dataset, all: &[Column]) -> Result<Layout, LerobotError> {
    let path = Path::new(&data_file(0)).to_owned();
    let full = batch(
        &path,
        all.iter().map(|c| (c.key.clone(), array(c))).collect(),
        None,
    )?;
    let mut layout = Layout {
        files: 0,
        episode_file: Vec::new(),
    };
    let mut file: Option<File> = None;
    let mut from = 0;
    for ep in &ds.episodes {
        let part = full.slice(from, ep.length);
        from += ep.length;
        if file.is_none() {
            file = Some(File::new(data_file(layout.files).into(), &part, None)?);
        }
        let f = file.as_mut().expect("a file is open");
        f.row_group(&part)?;
        layout.episode_file.push(layout.files);
        if f.writer.bytes_written() > DATA_FILE_MB * 1_000_000 {
            file.take().expect("a file is open").close(dir)?;
            layout.files += 1;
        }
    }
    if let Some(f) = file.take() {
        f.close(dir)?;
        layout.files += 1;
    }
    Ok(layout)
}

/// pandas' metadata for a frame indexed by `task` with one column `task_index`, as
/// `DataFrame.to_parquet` writes it: `pd.read_parquet` then makes `task` the index, which
/// lerobot looks the task string up in.
fn pandas_metadata() -> String {
    serde_json::json!({
        "index_columns": ["task"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                "numpy_type": "int64", "metadata": null},
            {"name": "task", "field_name": "task", "pandas_type": "unicode",
                "numpy_type": "object", "metadata": null}
        ],
        "attributes": {},
        "creator": {"library": "simple-bimanual", "version": env!("CARGO_PKG_VERSION")},
        "pandas_version": "2.3.3"
    })
    .to_string()
}

/// `meta/tasks.parquet`: `task_index`, `task`, rows sorted by `task_index` (lerobot looks a
/// task up by position), and the `pandas` metadata in the footer and the Arrow schema.
pub(super) fn write_tasks(dir: &Path, tasks: &[String]) -> Result<(), LerobotError> {
    let path = Path::new("meta/tasks.parquet");
    let pandas = pandas_metadata();
    let b = batch(
        path,
        vec![
            (
                "task_index".into(),
                Arc::new(Int64Array::from_iter_values(0..tasks.len() as i64)),
            ),
            (
                "task".into(),
                Arc::new(StringArray::from_iter_values(tasks)),
            ),
        ],
        Some(("pandas", &pandas)),
    )?;
    let mut f = File::new(
        path.into(),
        &b,
        Some(KeyValue::new("pandas".into(), pandas.clone())),
    )?;
    f.row_group(&b)?;
    f.close(dir)
}

/// An int64 column, one value per episode.
fn ints(v: impl IntoIterator<Item = usize>) -> ArrayRef {
    Arc::new(Int64Array::from_iter_values(
        v.into_iter().map(|x| x as i64),
    ))
}

/// A per-episode statistic: `list<double>` per episode (an image's `list<list<list<double>>>`,
/// 3 × 1 × 1), `count` `list<int64>`.
fn stat_column(per_episode: &[&Stats], name: &str) -> ArrayRef {
    if name == "count" {
        let mut b = ListBuilder::new(Int64Builder::new());
        for s in per_episode {
            b.values().append_value(s.count as i64);
            b.append(true);
        }
        return Arc::new(b.finish());
    }
    if per_episode.first().is_some_and(|s| s.image) {
        let mut b = ListBuilder::new(ListBuilder::new(ListBuilder::new(Float64Builder::new())));
        for s in per_episode {
            for v in s.values(name) {
                let channel = b.values();
                channel.values().values().append_value(v);
                channel.values().append(true);
                channel.append(true);
            }
            b.append(true);
        }
        return Arc::new(b.finish());
    }
    let mut b = ListBuilder::new(Float64Builder::new());
    for s in per_episode {
        b.values().append_slice(&s.values(name));
        b.append(true);
    }
    Arc::new(b.finish())
}

/// `meta/episodes/chunk-000/file-000.parquet`: per episode its index, tasks, length, data
/// file, global index range, each video's file and time span (one file per episode, from
/// t = 0), where this row lives, and every feature's statistics.
pub(super) fn write_episodes(
    dir: &Path,
    ds: &Dataset,
    layout: &Layout,
    stats: &[Vec<(String, Stats)>],
) -> Result<(), LerobotError> {
    let n = ds.episodes.len();
    let path = Path::new("meta/episodes/chunk-000/file-000.parquet");
    let mut tasks = ListBuilder::new(StringBuilder::new());
    for ep in &ds.episodes {
        tasks.values().append_value(&ds.tasks[ep.task_index]);
        tasks.append(true);
    }
    let mut from = Vec::with_capacity(n);
    let mut to = Vec::with_capacity(n);
    let mut at = 0;
    for ep in &ds.episodes {
        from.push(at);
        at += ep.length;
        to.push(at);
    }
    let mut cols: Vec<(String, ArrayRef)> = vec![
        ("episode_index".into(), ints(0..n)),
        ("tasks".into(), Arc::new(tasks.finish())),
        ("length".into(), ints(ds.episodes.iter().map(|e| e.length))),
        (
            "data/chunk_index".into(),
            ints(layout.episode_file.iter().map(|f| f / CHUNKS_SIZE)),
        ),
        (
            "data/file_index".into(),
            ints(layout.episode_file.iter().map(|f| f % CHUNKS_SIZE)),
        ),
        ("dataset_from_index".into(), ints(from)),
        ("dataset_to_index".into(), ints(to)),
    ];
    for v in &ds.videos {
        // One file per episode: its chunk and file index are the episode's (see video_file).
        debug_assert!(video_file(&v.key, 0).ends_with("file-000.mp4"));
        let key = |what: &str| format!("videos/{}/{what}", v.key);
        cols.push((key("chunk_index"), ints((0..n).map(|e| e / CHUNKS_SIZE))));
        cols.push((key("file_index"), ints((0..n).map(|e| e % CHUNKS_SIZE))));
        cols.push((
            key("from_timestamp"),
            Arc::new(arrow_array::Float64Array::from(vec![0.0; n])),
        ));
        let ends = ds
            .episodes
            .iter()
            .map(|e| e.length as f64 / f64::from(ds.fps));
        cols.push((
            key("to_timestamp"),
            Arc::new(arrow_array::Float64Array::from_iter_values(ends)),
        ));
    }
    cols.push((
        "meta/episodes/chunk_index".into(),
        ints(std::iter::repeat_n(0, n)),
    ));
    cols.push((
        "meta/episodes/file_index".into(),
        ints(std::iter::repeat_n(0, n)),
    ));
    if let Some(first) = stats.first() {
        for (f, (key, _)) in first.iter().enumerate() {
            let per_episode: Vec<&Stats> = stats.iter().map(|e| &e[f].1).collect();
            for name in STAT_NAMES {
                cols.push((
                    format!("stats/{key}/{name}"),
                    stat_column(&per_episode, name),
                ));
            }
        }
    }
    let b = batch(path, cols, None)?;
    let mut f = File::new(path.into(), &b, None)?;
    f.row_group(&b)?;
    f.close(dir)
}
