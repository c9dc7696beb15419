//! `crate_sync`: a dual-arm experiment of the paper (§V), see `--help`.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use simple_bimanual::app::bimanual_cmd;
use simple_bimanual::experiment::bimanual::crate_sync::ABOUT;

fn main() -> ExitCode {
    bimanual_cmd::main("crate_sync", ABOUT)
}
