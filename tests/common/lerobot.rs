//! Reading a LeRobotDataset back with arrow-rs, for `tests/lerobot_export.rs` and
//! `tests/lerobot_sources.rs`: a Parquet file as one record batch, typed columns, rows of
//! fixed-size-list columns, JSON files, a folder's names, and a log's execution rows.

use std::fs::File;
use std::path::Path;

use arrow_array::{Array, FixedSizeListArray, Float32Array, RecordBatch};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use simple_bimanual::execution::{LogRow, Phase};
use simple_bimanual::robot::Side;

/// A Parquet file's metadata and all its rows as one batch.
pub fn read(path: &Path) -> (parquet::file::metadata::ParquetMetaData, RecordBatch) {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let meta = b.metadata().as_ref().clone();
    let mut batches: Vec<RecordBatch> = b
        .with_batch_size(1 << 30)
        .build()
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(batches.len(), 1, "{}: read in one batch", path.display());
    (meta, batches.remove(0))
}

/// Column `name` as its array type.
pub fn col<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> &'a T {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .as_any()
        .downcast_ref::<T>()
        .unwrap_or_else(|| {
            panic!(
                "{name} has type {}",
                b.column_by_name(name).unwrap().data_type()
            )
        })
}

/// Row `i` of a fixed-size-list float32 column.
pub fn vector(b: &RecordBatch, name: &str, i: usize) -> Vec<f32> {
    let l: &FixedSizeListArray = col(b, name);
    let v = l.value(i);
    v.as_any()
        .downcast_ref::<Float32Array>()
        .unwrap()
        .values()
        .to_vec()
}

/// A JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The execution-phase rows of one arm.
pub fn rows(log: &[LogRow], side: Side) -> Vec<LogRow> {
    log.iter()
        .filter(|r| r.arm == side && r.phase == Phase::Execute)
        .copied()
        .collect()
}

/// The dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Names in `dir` (the staging folders a failed write would leave start with '.').
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
