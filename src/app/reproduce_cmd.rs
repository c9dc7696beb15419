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

/// On Ctrl-C, removes the temporary files of unfinished writes and exits with 130; the
/// fragments already written stay, for `--resume`. (A SIGKILL cannot be caught: the next run
/// removes what it left.)
fn clean_up_on_interrupt(out: &Path) {
    let out = out.to_owned();
    let _ = ctrlc::set_handler(move || {
        reproduce::remove_stale_temporaries(&out);
        eprintln!("\ninterrupted: finished units are kept; rerun with --resume");
        std::process::exit(130);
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
