//! The batch engine behind `simple reproduce` and `simple sweep`: the units of work of a list
//! of bound studies (jobs), run in parallel, deterministic, crash-safe, resumable and
//! shardable. It knows studies only through [`super::study::BoundStudy`].
//!
//! Each unit writes its result as a fragment, atomically, as soon as it is done (see
//! [`super::fragments`]). When all fragments of a study are there, its files are written
//! from them. So:
//! - the bytes do not depend on `--jobs` or on scheduling (every unit draws from its own seed);
//! - a killed run leaves only whole fragments, and `--resume` runs just the missing ones;
//! - `--shard K/N` runs units k with k mod N = K (over the whole plan), and `simple merge`
//!   joins the shards' fragments into exactly the files of the full run.
//!
//! Files: `plan` (jobs, plans, shards), `run` (running units into fragments), `failures`
//! (failed units' records), `gather` (shards into one folder), `reproduce` (the `reproduce`
//! batch, its merge and a single study run), `error`. Sweeps sit above the
//! engine (`super::sweep`) and use it as `reproduce` does.

mod error;
mod failures;
mod gather;
mod plan;
mod reproduce;
mod run;
#[cfg(test)]
mod tests;

pub use error::{diverged, storage_full, EngineError};
pub use failures::{failed_units, write_missing_units};
pub use gather::gather;
pub use plan::{job_fragments, read_plan, BadShard, Batch, Job, Shard};
pub use reproduce::{
    merge_reproduce, reproduce_batch, run, run_bound, shared_plan, RunOptions, RunReport,
};
pub use run::{run_batch, BatchReport, FailedUnit};
