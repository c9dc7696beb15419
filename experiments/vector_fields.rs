//! `vector_fields`: the position-only GP and GGP fields over a letter (paper Fig. 3) and the
//! pose + time-belief GGP field for several time beliefs (Fig. 5).
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::experiment::vector_fields::{write_all, FieldParams};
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
    /// Grid points per axis.
    #[arg(long, default_value_t = 25, value_parser = clap::value_parser!(u64).range(2..=400))]
    grid: u64,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Err(e) = simple_bimanual::experiment::plot::check_figure_font() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let (demo, name) = match letters::demo_or_builtin_b(args.demo.as_deref()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let params = FieldParams {
        grid: args.grid as usize,
        seed: args.seed,
        ..FieldParams::default()
    };
    match write_all(&args.out, &demo, &name, &params) {
        Ok(fields) => {
            println!("wrote {} fields to {}", fields.len(), args.out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
