//! Every study, in output order: the one list a new study is added to.

use super::study::DynStudy;

/// The studies `simple reproduce` runs, in the order of `results/README.md`.
pub fn all() -> [&'static dyn DynStudy; 9] {
    [
        &super::controller_checks::ControllerChecks,
        &super::vector_fields::VectorFields,
        &super::rollouts::Rollouts,
        &super::bimanual::crate_async::CrateAsync,
        &super::bimanual::crate_sync::CrateSync,
        &super::bimanual::handover::Handover,
        &super::user_studies::teleop::UserTeleop,
        &super::user_studies::corrections::UserCorrections,
        &super::lerobot::study::LerobotExample,
    ]
}

/// The benchmark's studies (issue 31): run by `simple run`, `simple sweep` and
/// `scripts/benchmark`, not by `simple reproduce`.
pub fn benchmark() -> [&'static dyn DynStudy; 1] {
    [&super::bench_demos::BenchDemos]
}

/// The study named `name`, if there is one.
pub fn find(name: &str) -> Option<&'static dyn DynStudy> {
    all()
        .into_iter()
        .chain(benchmark())
        .find(|s| s.name() == name)
}

/// The names of every study, for messages.
pub fn names() -> Vec<&'static str> {
    all().iter().chain(&benchmark()).map(|s| s.name()).collect()
}
