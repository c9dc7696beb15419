//! `simple reproduce` and `simple merge`: the batch engine over every study.

use std::path::{Path, PathBuf};

use super::{check_writable, CliError};
use crate::experiment::engine::{self, RunOptions, Shard};
use crate::experiment::Plan;

/// On Ctrl-C, removes the temporary files of unfinished writes and exits with 130; the
/// fragments already written stay, for `--resume`. (A SIGKILL cannot be caught: the next run
/// removes what it left.)
fn clean_up_on_interrupt(out: &Path) {
    let out = out.to_owned();
    let _ = ctrlc::set_handler(move || {
        crate::io::remove_stale_temporaries(&out);
        eprintln!("\ninterrupted: finished units are kept; rerun with --resume");
        std::process::exit(130);
    });
}

/// A reproduce run, validated.
pub struct ReproduceInputs {
    /// Output folder (checked to be writable).
    pub out: PathBuf,
    /// What to run.
    pub plan: Plan,
    /// Worker threads.
    pub jobs: usize,
    /// Only the missing units.
    pub resume: bool,
    /// Only this shard.
    pub shard: Option<Shard>,
}

/// `simple reproduce`.
pub fn reproduce(inputs: ReproduceInputs) -> Result<String, CliError> {
    check_writable(&inputs.out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    clean_up_on_interrupt(&inputs.out);
    let report = engine::run(&RunOptions {
        out: inputs.out.clone(),
        plan: inputs.plan.clone(),
        jobs: inputs.jobs,
        resume: inputs.resume,
        shard: inputs.shard,
    })?;
    let mut text = format!(
        "ran {} units ({} already done); finished: {}\n",
        report.ran,
        report.skipped,
        if report.finished.is_empty() {
            "none (run the other shards, then `simple merge`)".to_owned()
        } else {
            report.finished.join(", ")
        }
    );
    if !report.failed.is_empty() {
        let failed = report
            .failed
            .iter()
            .map(|f| {
                format!(
                    "  {}/{} (seed {}): {}",
                    f.study, f.unit, inputs.plan.seed, f.error
                )
            })
            .collect();
        return Err(CliError::failure(Incomplete { done: text, failed }));
    }
    text.push_str(&format!("wrote {}\n", inputs.out.display()));
    Ok(text)
}

/// A batch with failed units.
#[derive(Debug, thiserror::Error)]
#[error("{done}{} units failed:\n{}", failed.len(), failed.join("\n"))]
struct Incomplete {
    /// What the run did.
    done: String,
    /// One line per failed unit.
    failed: Vec<String>,
}

/// `simple merge`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, CliError> {
    check_writable(out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let finished = engine::merge(dirs, out)?;
    Ok(format!(
        "merged {} folders; finished: {}\n",
        dirs.len(),
        finished.join(", ")
    ))
}
