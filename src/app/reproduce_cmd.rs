//! `simple reproduce` and `simple merge`.

use std::path::{Path, PathBuf};

use super::{check_writable, CliError};
use crate::experiment::reproduce::{self, Plan, RunOptions, Shard};

fn to_cli(e: crate::Error) -> CliError {
    match e {
        crate::Error::Mujoco(m) => CliError::failure(m.to_string()),
        other => CliError::bad_input(other.to_string()),
    }
}

/// Exit code after SIGINT, SIGTERM or SIGHUP: 128 + SIGINT's number, as a shell reports Ctrl-C.
/// The three share it because the `ctrlc` crate runs one handler for all of them and does not
/// say which one arrived.
pub const EXIT_INTERRUPTED: i32 = 130;

/// On Ctrl-C, SIGTERM (Slurm's `scancel`, `scontrol requeue`, preemption) or SIGHUP: waits for
/// the fragment writes in flight to land, removes the temporary files of unfinished writes and
/// exits with [`EXIT_INTERRUPTED`] at once, abandoning the units in progress; the fragments
/// already written stay, for `--resume`. (A SIGKILL cannot be caught: the next run removes
/// what it left.)
fn clean_up_on_interrupt(out: &Path) {
    let out = out.to_owned();
    let _ = ctrlc::set_handler(move || {
        // Held until exit: no worker starts a new temporary file after the sweep below.
        let _no_more_writes = crate::io::stop_writes();
        reproduce::remove_stale_temporaries(&out);
        eprintln!("\ninterrupted: finished units are kept; rerun with --resume");
        std::process::exit(EXIT_INTERRUPTED);
    });
}

pub fn reproduce(
    out: &Path,
    plan: Plan,
    jobs: usize,
    resume: bool,
    shard: Option<Shard>,
) -> Result<String, CliError> {
    check_writable(out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    clean_up_on_interrupt(out);
    let opts = RunOptions {
        out: out.to_owned(),
        plan,
        jobs,
        resume,
        shard,
    };
    let report = reproduce::run(&opts).map_err(to_cli)?;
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
        let list: Vec<String> = report
            .failed
            .iter()
            .map(|(u, e)| format!("  {u}: {e}"))
            .collect();
        return Err(CliError::failure(format!(
            "{text}{} units failed:\n{}",
            report.failed.len(),
            list.join("\n")
        )));
    }
    text.push_str(&format!("wrote {}\n", out.display()));
    Ok(text)
}

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, CliError> {
    check_writable(out)?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let finished = reproduce::merge(dirs, out).map_err(to_cli)?;
    Ok(format!(
        "merged {} folders; finished: {}\n",
        dirs.len(),
        finished.join(", ")
    ))
}
