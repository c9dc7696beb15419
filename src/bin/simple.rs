//! `simple`: the command-line tool of simple-bimanual (see `simple --help`). Parsing,
//! validation and dispatch live in `simple_bimanual::app::cli`.
#![forbid(unsafe_code)]

fn main() -> std::process::ExitCode {
    simple_bimanual::app::cli::main()
}
