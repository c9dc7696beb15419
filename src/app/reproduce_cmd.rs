//! `simple reproduce` and `simple merge`: the batch engine over every study.

use std::path::{Path, PathBuf};

use super::{check_writable, CliError};
use crate::experiment::engine::{self, RunOptions, Shard};
use crate::experiment::Plan;

/// Exit code after SIGINT, SIGTERM or SIGHUP: 128 + SIGINT's number, as a shell reports Ctrl-C.
/// The three share it because the `ctrlc` crate runs one handler for all of them and does not
/// say which one arrived.
pub const EXIT_INTERRUPTED: i32 = 130;

/// On Ctrl-C, SIGTERM (Slurm's `scancel`, `scontrol requeue`, preemption) or SIGHUP: waits for
/// the fragment writes in flight to land, removes the temporary files of unfinished writes and
/// exits with [`EXIT_INTERRUPTED`] at once, abandoning the units in progress; the fragments
/// already written stay, for `--resume`. (A SIGKILL cannot be caught: the next run removes
/// what it left.)
pub(super) fn clean_up_on_interrupt(out: &Path) {
    let out = out.to_owned();
    let _ = ctrlc::set_handler(move || {
        // Held until exit: no worker starts a new temporary file after the sweep below.
        let _no_more_writes = crate::io::stop_writes();
        crate::io::remove_stale_temporaries(&out);
        eprintln!("\ninterrupted: finished units are kept; rerun with --resume");
        std::process::exit(EXIT_INTERRUPTED);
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

/// Reads the revision every manifest names now, once per process (a later edit of the tree
/// does not reach the manifests of a run under way), and warns when the tree has uncommitted
/// changes: results written from it name no commit that exists.
pub fn read_revision_now() {
    let revision = crate::io::git_revision();
    if revision.ends_with("-dirty") {
        eprintln!(
            "warning: the source tree has uncommitted changes: the manifests will name \
             {revision}, a revision no commit holds; commit first for results that can be \
             traced"
        );
    }
}

/// `simple reproduce`.
pub fn reproduce(inputs: ReproduceInputs) -> Result<String, CliError> {
    check_writable(&inputs.out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    read_revision_now();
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
        return Err(CliError::incomplete(Incomplete {
            done: text,
            failed,
            out: inputs.out.clone(),
        }));
    }
    text.push_str(&format!("wrote {}\n", inputs.out.display()));
    Ok(text)
}

/// A batch with failed units.
#[derive(Debug, thiserror::Error)]
#[error(
    "{done}incomplete: {} units failed (listed in {}; the rest is written; rerun with --resume \
     to retry only them):\n{}",
    failed.len(),
    out.join("failures.csv").display(),
    failed.join("\n")
)]
pub struct Incomplete {
    /// What the run did.
    pub done: String,
    /// One line per failed unit.
    pub failed: Vec<String>,
    /// The output folder.
    pub out: PathBuf,
}

/// `simple merge`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, CliError> {
    check_writable(out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let finished = crate::experiment::merge::merge(dirs, out)?;
    let text = format!(
        "merged {} folders; finished: {}\n",
        dirs.len(),
        finished.join(", ")
    );
    if out.join("failures.csv").is_file() {
        return Err(CliError::incomplete(Incomplete {
            done: text,
            failed: vec![format!("  see {}", out.join("failures.csv").display())],
            out: out.to_owned(),
        }));
    }
    Ok(text)
}
