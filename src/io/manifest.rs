//! `manifest.json` beside every result: what produced it (the study, the crate version, the
//! git revision, the MuJoCo version) and the exact parameters it ran with. No wall-clock time,
//! so that equal runs give equal bytes.

use std::path::Path;

use super::atomic::{write_atomic, IoError};

/// Every manifest: what wrote the folder, with which versions, and the complete
/// configuration it ran with (`config`, which `--config manifest.json` gives back to rerun
/// it), plus what else the study records about its inputs (`about`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Manifest<'a, C: serde::Serialize> {
    /// The study or command that wrote the folder.
    pub experiment: &'a str,
    /// This crate's version.
    pub crate_version: &'static str,
    /// The git revision built from ("-dirty" with local changes).
    pub git_revision: &'static str,
    /// `mj_version()` of the loaded MuJoCo (222 for 2.2.2).
    pub mujoco_version: i32,
    /// The complete, resolved configuration.
    pub config: &'a C,
    /// Anything else about the inputs (the demonstration used, units), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub about: Option<serde_json::Value>,
}

/// Writes `dir/manifest.json` for `experiment` with its configuration.
pub fn write_manifest(
    dir: &Path,
    experiment: &str,
    config: &impl serde::Serialize,
) -> Result<(), IoError> {
    write_manifest_about(dir, experiment, config, None)
}

/// [`write_manifest`] with notes about the inputs.
pub fn write_manifest_about(
    dir: &Path,
    experiment: &str,
    config: &impl serde::Serialize,
    about: Option<serde_json::Value>,
) -> Result<(), IoError> {
    let manifest = Manifest {
        experiment,
        crate_version: env!("CARGO_PKG_VERSION"),
        git_revision: env!("SIMPLE_GIT_REVISION"),
        mujoco_version: crate::mujoco::library_version(),
        config,
        about,
    };
    let text = super::json::to_pretty(&manifest);
    write_atomic(&dir.join("manifest.json"), text.as_bytes())
}
