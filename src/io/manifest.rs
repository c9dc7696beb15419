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
    /// The git revision of the source tree ("-dirty" with local changes), read when the
    /// process first writes a manifest (`git_revision()`).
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
        git_revision: git_revision(),
        mujoco_version: crate::mujoco::library_version(),
        config,
        about,
    };
    let text = super::json::to_pretty(&manifest);
    write_atomic(&dir.join("manifest.json"), text.as_bytes())
}

/// The git revision of the checkout this program was built from (its source folder), with
/// "-dirty" if a tracked source has changed (Cargo.toml, Cargo.lock, build.rs, src/, models/,
/// experiments/: what a run's results follow from; see `io/git.rs`), or "unknown" outside a
/// checkout (a crate built from a tarball, a folder moved away). Read once per process, when
/// first asked, so that it is the revision a run actually starts from; reading it at build
/// time instead would either be stale or make every commit rebuild the crate.
pub fn git_revision() -> &'static str {
    static REVISION: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    REVISION.get_or_init(|| super::git::revision(Path::new(env!("CARGO_MANIFEST_DIR"))))
}
