//! What a batch is: its [`Job`]s (a bound study and the label of its fragments' folder), the
//! plan stored beside them (compared on `--resume` and merge), the shards of `--shard K/N`, and
//! the fragments of a job as read back.

use std::path::{Path, PathBuf};

use super::super::fragments::{read_fragment, units_dir};
use super::super::study::BoundStudy;
use super::error::EngineError;
use crate::io::{write_atomic, IoError};

/// A shard K/N (0 ≤ K < N): the units k with k mod N = K.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K.
    pub index: usize,
    /// N.
    pub count: usize,
}

/// A malformed `--shard`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{text:?}: expected K/N with 0 ≤ K < N, e.g. 0/4")]
pub struct BadShard {
    /// What was given.
    pub text: String,
}

impl std::str::FromStr for Shard {
    type Err = BadShard;
    fn from_str(s: &str) -> Result<Shard, BadShard> {
        let bad = || BadShard { text: s.to_owned() };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// One job of a batch: a bound study and the label of its fragments' folder.
pub struct Job<'a> {
    /// The fragments' folder under `.units/`.
    pub label: String,
    /// The study and its configuration.
    pub bound: Box<dyn BoundStudy + 'a>,
}

/// What a batch is: the plan (stored as `.units/plan.json`, compared on `--resume` and
/// merge) and its jobs.
pub struct Batch<'a> {
    /// The plan, as JSON: `{"kind": "reproduce", ...}` or `{"kind": "sweep", ...}`.
    pub plan: serde_json::Value,
    /// The jobs, in output order.
    pub jobs: Vec<Job<'a>>,
}

pub(super) fn plan_path(out: &Path) -> PathBuf {
    units_dir(out).join("plan.json")
}

pub(super) fn write_plan(out: &Path, plan: &serde_json::Value) -> Result<(), IoError> {
    let dir = units_dir(out);
    std::fs::create_dir_all(&dir).map_err(|e| IoError::new(&dir, e))?;
    write_atomic(
        &plan_path(out),
        &serde_json::to_vec(plan).expect("plain data"),
    )
}

/// The plan stored in a batch folder, if any.
pub fn read_plan(dir: &Path) -> Result<serde_json::Value, EngineError> {
    let path = plan_path(dir);
    let bytes = std::fs::read(&path).map_err(|e| IoError::new(&path, e))?;
    serde_json::from_slice(&bytes).map_err(|source| EngineError::BadPlan { path, source })
}

/// A unit of the whole batch: its job and its index there.
#[derive(Debug, Clone, Copy)]
pub(super) struct UnitRef {
    pub(super) job: usize,
    pub(super) unit: usize,
}

pub(super) fn all_units(jobs: &[Job<'_>]) -> Vec<UnitRef> {
    jobs.iter()
        .enumerate()
        .flat_map(|(j, b)| (0..b.bound.units().len()).map(move |u| UnitRef { job: j, unit: u }))
        .collect()
}

/// A job's fragments in unit order, if every one is there.
pub fn job_fragments(out: &Path, job: &Job<'_>) -> Option<Vec<Vec<u8>>> {
    job.bound
        .units()
        .iter()
        .map(|u| read_fragment(out, &job.label, u))
        .collect()
}

