//! Experiments, sixth floor: one module per study, each behind the one [`Study`] trait, and
//! the batch engine that runs their units of work in parallel, deterministically, resumably
//! and in shards ([`engine`], [`fragments`], [`progress`]), with the results README composed
//! from the studies' typed summaries ([`results_readme`]), figures drawn by [`plot`], videos
//! of replayed runs by [`movie`], runs exported as LeRobotDatasets by [`lerobot`], and the
//! dual-arm tasks as step-at-a-time environments ([`env`](mod@env)).

pub mod bench_demos;
pub mod bimanual;
pub mod config;
pub mod controller_checks;
pub mod engine;
pub mod env;
pub mod fragments;
pub mod lerobot;
pub mod merge;
pub mod movie;
pub mod parallel;
pub mod plot;
pub mod progress;
pub mod registry;
pub mod results_readme;
pub mod rollouts;
pub mod safety;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod user_studies;
pub mod vector_fields;

pub use study::{BoundStudy, DynStudy, Metric, Plan, RunRow, Study, StudyError, StudySummary};
