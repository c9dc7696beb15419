//! `manifest.json` beside every result: what produced it (the study, the crate version, the
//! git revision, the MuJoCo version) and the exact parameters it ran with. No wall-clock time,
//! so that equal runs give equal bytes.

use std::path::Path;

use super::atomic::{write_atomic, IoError};

/// The fixed part of every manifest.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Manifest<'a, P: serde::Serialize> {
    /// The study or command that wrote the folder.
    pub experiment: &'a str,
    /// This crate's version.
    pub crate_version: &'static str,
    /// The git revision built from ("-dirty" with local changes).
    pub git_revision: &'static str,
    /// `mj_version()` of the loaded MuJoCo (222 for 2.2.2).
    pub mujoco_version: i32,
    /// The exact parameters.
    pub parameters: &'a P,
}

/// Writes `dir/manifest.json` for `experiment` with `parameters`.
pub fn write_manifest(
    dir: &Path,
    experiment: &str,
    parameters: &impl serde::Serialize,
) -> Result<(), IoError> {
    let manifest = Manifest {
        experiment,
        crate_version: env!("CARGO_PKG_VERSION"),
        git_revision: env!("SIMPLE_GIT_REVISION"),
        mujoco_version: crate::mujoco::library_version(),
        parameters,
    };
    let text = super::json::to_pretty(&manifest);
    write_atomic(&dir.join("manifest.json"), text.as_bytes())
}
