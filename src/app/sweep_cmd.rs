//! `simple sweep SPEC.toml`: a study over a grid of configuration values × seeds.

use std::path::{Path, PathBuf};

use super::{check_writable, CliError};
use crate::experiment::engine::Shard;
use crate::experiment::sweep::{self, Sweep, SweepError, SweepOptions};

impl From<SweepError> for CliError {
    /// Every problem of a spec is the user's (exit code 2); the engine's are judged as the
    /// engine's.
    fn from(e: SweepError) -> CliError {
        match e {
            SweepError::Engine(e) => e.into(),
            other => CliError::bad_input(other),
        }
    }
}

impl From<crate::experiment::merge::MergeError> for CliError {
    fn from(e: crate::experiment::merge::MergeError) -> CliError {
        use crate::experiment::merge::MergeError;
        match e {
            MergeError::Engine(e) => e.into(),
            MergeError::Sweep(e) => e.into(),
        }
    }
}

/// A sweep, validated: the spec read and every variant's configuration resolved.
pub struct SweepInputs {
    /// The sweep.
    pub sweep: Sweep,
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// Run only the missing units.
    pub resume: bool,
    /// Run only this shard.
    pub shard: Option<Shard>,
}

impl SweepInputs {
    /// Reads the spec (nothing is written when it is bad).
    pub fn new(
        spec: &Path,
        out: Option<PathBuf>,
        jobs: usize,
        resume: bool,
        shard: Option<Shard>,
    ) -> Result<SweepInputs, CliError> {
        let sweep = Sweep::read(spec)?;
        let out = out.unwrap_or_else(|| {
            let stem = spec
                .file_stem()
                .map_or_else(|| "sweep".to_owned(), |s| s.to_string_lossy().into_owned());
            PathBuf::from("results").join("sweeps").join(stem)
        });
        Ok(SweepInputs {
            sweep,
            out,
            jobs,
            resume,
            shard,
        })
    }
}

/// `simple sweep`.
pub fn run(inputs: SweepInputs) -> Result<String, CliError> {
    check_writable(&inputs.out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    super::reproduce_cmd::read_revision_now();
    super::reproduce_cmd::clean_up_on_interrupt(&inputs.out);
    let s = &inputs.sweep;
    eprintln!(
        "sweep of {}: {} variants × {} seeds",
        s.spec.study,
        s.variants.len(),
        s.spec.seeds.len()
    );
    let report = sweep::run(
        s,
        &SweepOptions {
            out: inputs.out.clone(),
            jobs: inputs.jobs,
            resume: inputs.resume,
            shard: inputs.shard,
        },
    )?;
    if !report.failed.is_empty() {
        let failed: Vec<String> = report
            .failed
            .iter()
            .map(|f| format!("  {}/{}: {}", f.study, f.unit, f.error))
            .collect();
        return Err(CliError::incomplete(super::reproduce_cmd::Incomplete {
            done: format!(
                "ran {} units ({} already done); {}\n",
                report.ran,
                report.skipped,
                report.finished.join(", ")
            ),
            failed,
            out: inputs.out.clone(),
        }));
    }
    Ok(format!(
        "ran {} units ({} already done); {}\n",
        report.ran,
        report.skipped,
        if report.finished.is_empty() {
            "not finished (run the other shards, then `simple merge`)".to_owned()
        } else {
            format!("wrote {}", inputs.out.display())
        }
    ))
}
