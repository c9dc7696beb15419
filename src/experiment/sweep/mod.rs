//! `simple sweep`: a study run over a grid of configuration values × seeds as one batch, in the
//! same engine as `simple reproduce` (bytes independent of `--jobs` and of sharding, atomic
//! fragments, `--resume`, progress), written as tidy tables with uncertainty:
//! `runs.csv` (one row per execution, rollout or check), `variants.csv` (per variant and
//! metric: n, mean, standard deviation and a 95 % Student-t interval, or a success rate with
//! its Wilson interval), a figure per headline metric and swept axis, `manifest.json` (the
//! spec and every variant's resolved configuration) and `README.md`.
//!
//! A spec (TOML):
//! ```toml
//! study = "rollouts"        # any study of `simple run`
//! seeds = [0, 1, 2]         # each variant runs once per seed
//! quick = false             # start from the quick sizes
//! keep_runs = false         # also write each run's own study folder under runs/
//! [base]                    # configuration keys for every variant (as a --config file)
//! rollouts = 200
//! [grid]                    # Cartesian product of these axes, in this order
//! "policy.lambda_time_s" = [0.02, 0.05, 0.1, 0.2]
//! [zip]                     # paired lists of equal length: together one more axis
//! "noise_std" = [0.005, 0.01]
//! ```

mod figure;
mod run;
mod spec;
mod tables;

pub use run::{merge, run, SweepOptions};
pub use spec::{cell, Axis, Sweep, SweepError, SweepSpec, Variant, MAX_RUNS, MAX_UNITS};
