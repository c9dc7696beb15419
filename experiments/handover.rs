//! `handover`: a dual-arm experiment of the paper (§V), see `--help`.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use simple_bimanual::app::bimanual_cmd;
use simple_bimanual::experiment::bimanual::handover::ABOUT;

fn main() -> ExitCode {
    bimanual_cmd::main("handover", ABOUT)
}
