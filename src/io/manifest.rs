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

/// The git revision of the checkout this program was built from (its source folder's
/// `.git`), with "-dirty" if tracked files have changed, or "unknown" outside a checkout (a
/// crate built from a tarball, a folder moved away). Read once per process, when first asked,
/// so that it is the revision a run actually starts from; reading it at build time instead
/// would either be stale or make every commit rebuild the crate.
pub fn git_revision() -> &'static str {
    static REVISION: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    REVISION.get_or_init(|| {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let Some(head) = head_commit(&repo.join(".git")) else {
            return "unknown".to_owned();
        };
        // `--no-optional-locks`: a plain `git status` may rewrite .git/index to refresh its
        // stat data, which a read must not do. Without git on PATH the state is not known,
        // and the revision is given as it is.
        let dirty = std::process::Command::new("git")
            .arg("-C")
            .arg(repo)
            .args([
                "--no-optional-locks",
                "status",
                "--porcelain",
                "--untracked-files=no",
            ])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .is_some_and(|o| !o.stdout.is_empty());
        if dirty {
            format!("{head}-dirty")
        } else {
            head
        }
    })
}

/// The commit `HEAD` names in the git folder `git`: a detached hash, or the hash of the branch
/// it points to (a loose ref, else the packed refs). In a linked work tree `.git` is a file
/// naming the tree's own folder (`gitdir: …`), whose `commondir` holds the shared refs.
fn head_commit(git: &Path) -> Option<String> {
    let is_hash = |s: &str| s.len() == 40 && s.bytes().all(|b| b.is_ascii_hexdigit());
    let (own, common) = if git.is_file() {
        let text = std::fs::read_to_string(git).ok()?;
        let own = git.parent()?.join(text.trim().strip_prefix("gitdir: ")?);
        let common = std::fs::read_to_string(own.join("commondir"))
            .map_or_else(|_| own.clone(), |c| own.join(c.trim()));
        (own, common)
    } else {
        (git.to_owned(), git.to_owned())
    };
    let head = std::fs::read_to_string(own.join("HEAD")).ok()?;
    let head = head.trim();
    let Some(name) = head.strip_prefix("ref: ") else {
        return is_hash(head).then(|| head.to_owned());
    };
    let git = common;
    if let Ok(hash) = std::fs::read_to_string(git.join(name)) {
        let hash = hash.trim();
        return is_hash(hash).then(|| hash.to_owned());
    }
    let packed = std::fs::read_to_string(git.join("packed-refs")).ok()?;
    packed.lines().find_map(|l| {
        let (hash, r) = l.split_once(' ')?;
        (r == name && is_hash(hash)).then(|| hash.to_owned())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_is_read_from_a_loose_ref_a_packed_ref_or_a_detached_hash() {
        let dir = std::env::temp_dir().join(format!("simple-git-{}", std::process::id()));
        let git = dir.join(".git");
        std::fs::create_dir_all(git.join("refs/heads")).unwrap();
        let a = "0123456789abcdef0123456789abcdef01234567";
        let b = "89abcdef0123456789abcdef0123456789abcdef";
        std::fs::write(git.join("HEAD"), "ref: refs/heads/main\n").unwrap();
        std::fs::write(git.join("refs/heads/main"), format!("{a}\n")).unwrap();
        assert_eq!(head_commit(&git).as_deref(), Some(a));
        std::fs::remove_file(git.join("refs/heads/main")).unwrap();
        std::fs::write(
            git.join("packed-refs"),
            format!("# pack-refs with: peeled\n{b} refs/heads/main\n"),
        )
        .unwrap();
        assert_eq!(head_commit(&git).as_deref(), Some(b));
        std::fs::write(git.join("HEAD"), format!("{a}\n")).unwrap();
        assert_eq!(head_commit(&git).as_deref(), Some(a));
        std::fs::write(git.join("HEAD"), "ref: refs/heads/gone\n").unwrap();
        assert_eq!(head_commit(&git), None);
        assert_eq!(head_commit(&dir.join("nothing")), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
