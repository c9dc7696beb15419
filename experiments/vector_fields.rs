//! `vector_fields`: the position-only GP and GGP fields over a letter (paper Fig. 3) and the
//! pose + time-belief GGP field for several time beliefs (Fig. 5).
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::app::run_cmd::ConfigArgs;
use simple_bimanual::app::{self, CliError};
use simple_bimanual::experiment::plot::check_figure_font;
use simple_bimanual::experiment::vector_fields::{write_all, FieldParams, VectorFields};
use simple_bimanual::experiment::{Plan, Study};
use simple_bimanual::policy::letters;

/// GP vs GGP vector fields and time-belief fields on a 2-D demonstration. Writes field.csv
/// (field, t_b_s, x, y, u, v, uncertainty), demo.csv, manifest.json, gp_vs_ggp.svg/.png and
/// time_belief.svg/.png.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder (created if missing).
    #[arg(long, default_value = "results/vector_fields")]
    out: PathBuf,
    /// Seed (recorded in the manifest; the fields themselves are deterministic).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A 2-D demonstration CSV with columns t,x,y (default: the built-in letter B).
    #[arg(long)]
    demo: Option<PathBuf>,
    /// Grid points per axis (grid).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=400))]
    grid: Option<u64>,
    /// --config, --set, --print-config.
    #[command(flatten)]
    config: ConfigArgs,
}

fn run(args: Args) -> Result<String, CliError> {
    let mut sugar = vec![format!("seed={}", args.seed)];
    if let Some(g) = args.grid {
        sugar.push(format!("grid={g}"));
    }
    let plan = Plan {
        quick: false,
        seed: args.seed,
        log_rate_hz: 50.0,
    };
    let params: FieldParams = args
        .config
        .layers(&sugar)?
        .resolve(&VectorFields.config(&plan))?;
    if args.config.print_config {
        return Ok(simple_bimanual::io::layered::to_toml(&params));
    }
    check_figure_font().map_err(CliError::failure)?;
    let (demo, name) = letters::demo_or_builtin_b(args.demo.as_deref())?;
    let fields = write_all(&args.out, &demo, &name, &params).map_err(CliError::failure)?;
    Ok(format!(
        "wrote {} fields to {}\n",
        fields.len(),
        args.out.display()
    ))
}

fn main() -> ExitCode {
    app::exit(run(Args::parse()))
}
