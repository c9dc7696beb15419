//! The git revision a run starts from, read from the checkout's own files: `HEAD` and its
//! ref for the commit, and the index's stat data for whether the sources have changed. No
//! `git` process: a short run used to spend half its time in `git status`, which on a fresh
//! clone re-reads and hashes every racily clean file of the whole tree (results included) at
//! each call, since `--no-optional-locks` keeps it from writing the refreshed index back.
//!
//! "The sources" are what a run's results follow from: [`SOURCES`]. A change elsewhere
//! (results, the README, the Python package) does not make a run's revision dirty.

use std::path::{Path, PathBuf};

use sha1::{Digest, Sha1};

/// The tracked paths whose changes make the revision dirty: the program's own sources and
/// build files, the models it loads and the experiment configurations it reads.
pub const SOURCES: [&str; 6] = [
    "Cargo.toml",
    "Cargo.lock",
    "build.rs",
    "src/",
    "models/",
    "experiments/",
];

/// The commit the work tree `repo` stands on, with "-dirty" if a tracked file of
/// [`SOURCES`] differs from the index, or "unknown" outside a checkout. A source tree whose
/// index cannot be read (another index version, a SHA-256 repository) is asked of `git`
/// itself, over [`SOURCES`] only.
pub fn revision(repo: &Path) -> String {
    let Some(git) = GitDir::find(repo) else {
        return "unknown".to_owned();
    };
    let Some(head) = git.head_commit() else {
        return "unknown".to_owned();
    };
    let dirty = match sources_changed(&git, repo) {
        Some(changed) => changed,
        None => git_status_says_changed(repo),
    };
    if dirty {
        format!("{head}-dirty")
    } else {
        head
    }
}

/// A checkout's git folders: its own (HEAD, the index) and the common one (refs). In a linked
/// work tree `.git` is a file naming the tree's own folder (`gitdir: …`), whose `commondir`
/// holds the shared refs.
struct GitDir {
    own: PathBuf,
    common: PathBuf,
}

impl GitDir {
    fn find(repo: &Path) -> Option<Self> {
        let git = repo.join(".git");
        if git.is_file() {
            let text = std::fs::read_to_string(&git).ok()?;
            let own = repo.join(text.trim().strip_prefix("gitdir: ")?);
            let common = std::fs::read_to_string(own.join("commondir"))
                .map_or_else(|_| own.clone(), |c| own.join(c.trim()));
            Some(Self { own, common })
        } else if git.is_dir() {
            Some(Self {
                own: git.clone(),
                common: git,
            })
        } else {
            None
        }
    }

    /// The commit `HEAD` names: a detached hash, or the hash of the branch it points to (a
    /// loose ref, else the packed refs).
    fn head_commit(&self) -> Option<String> {
        let is_hash = |s: &str| s.len() == 40 && s.bytes().all(|b| b.is_ascii_hexdigit());
        let head = std::fs::read_to_string(self.own.join("HEAD")).ok()?;
        let head = head.trim();
        let Some(name) = head.strip_prefix("ref: ") else {
            return is_hash(head).then(|| head.to_owned());
        };
        if let Ok(hash) = std::fs::read_to_string(self.common.join(name)) {
            let hash = hash.trim();
            return is_hash(hash).then(|| hash.to_owned());
        }
        let packed = std::fs::read_to_string(self.common.join("packed-refs")).ok()?;
        packed.lines().find_map(|l| {
            let (hash, r) = l.split_once(' ')?;
            (r == name && is_hash(hash)).then(|| hash.to_owned())
        })
    }

    /// Whether the repository names its objects by SHA-256 (whose index entries are longer).
    fn is_sha256(&self) -> bool {
        std::fs::read_to_string(self.common.join("config")).is_ok_and(|c| {
            c.lines()
                .map(|l| l.split_whitespace().collect::<String>())
                .any(|l| l.eq_ignore_ascii_case("objectformat=sha256"))
        })
    }
}

/// One entry of the index: the stat data git recorded and the blob's hash.
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    path: String,
    mtime: (u32, u32),
    size: u32,
    mode: u32,
    hash: [u8; 20],
    /// The merge stage (0 outside a conflict).
    stage: u16,
    /// Git is told to take the file as unchanged (`update-index --assume-unchanged`).
    assume_valid: bool,
}

/// The entries of an index file (versions 2 and 3, SHA-1), or None for anything else. The
/// layout is git's `Documentation/gitformat-index.txt`: a 12-byte header, then per entry ten
/// 32-bit stat fields, the 20-byte hash, 16 bits of flags (12 of them the path's length), 16
/// more in version 3 when the extended bit is set, the path, and NULs padding the entry to a
/// multiple of 8 bytes.
fn parse_index(bytes: &[u8]) -> Option<Vec<Entry>> {
    let u32_at = |at: usize| -> Option<u32> {
        Some(u32::from_be_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
    };
    if bytes.get(0..4)? != b"DIRC" {
        return None;
    }
    let version = u32_at(4)?;
    if !(2..=3).contains(&version) {
        return None;
    }
    let count = usize::try_from(u32_at(8)?).ok()?;
    let mut entries = Vec::with_capacity(count.min(1 << 16));
    let mut at = 12;
    for _ in 0..count {
        let start = at;
        let mtime = (u32_at(at + 8)?, u32_at(at + 12)?);
        let mode = u32_at(at + 24)?;
        let size = u32_at(at + 36)?;
        let hash: [u8; 20] = bytes.get(at + 40..at + 60)?.try_into().ok()?;
        let flags = u16::from_be_bytes(bytes.get(at + 60..at + 62)?.try_into().ok()?);
        at += 62;
        if flags & 0x4000 != 0 {
            if version < 3 {
                return None;
            }
            at += 2;
        }
        let len = bytes.get(at..)?.iter().position(|&b| b == 0)?;
        let path = std::str::from_utf8(&bytes[at..at + len]).ok()?.to_owned();
        at += len;
        // 1 to 8 NULs, to the next multiple of 8 from the entry's start.
        at = start + (at - start + 8) / 8 * 8;
        entries.push(Entry {
            path,
            mtime,
            size,
            mode,
            hash,
            stage: (flags >> 12) & 0x3,
            assume_valid: flags & 0x8000 != 0,
        });
    }
    Some(entries)
}

fn is_source(path: &str) -> bool {
    SOURCES.iter().any(|s| {
        if s.ends_with('/') {
            path.starts_with(s)
        } else {
            path == *s
        }
    })
}

/// git's hash of a file's content as a blob: SHA-1 of `blob <len>\0<content>`.
fn blob_hash(content: &[u8]) -> [u8; 20] {
    let mut h = Sha1::new();
    h.update(format!("blob {}\0", content.len()).as_bytes());
    h.update(content);
    h.finalize().into()
}

/// Whether any tracked source file differs from its index entry, as `git status` would see
/// it: gone, another size, another executable bit, or, where its stat data does not prove it
/// unchanged (another mtime, or written in the second the index was, git's "racily clean"),
/// content whose blob hash is not the entry's. None where the index cannot be read.
fn sources_changed(git: &GitDir, repo: &Path) -> Option<bool> {
    if git.is_sha256() {
        return None;
    }
    let index_path = git.own.join("index");
    let bytes = std::fs::read(&index_path).ok()?;
    let index_mtime = std::fs::metadata(&index_path).ok()?.modified().ok()?;
    let entries = parse_index(&bytes)?;
    Some(
        entries
            .iter()
            .filter(|e| is_source(&e.path))
            .any(|e| entry_changed(e, &repo.join(&e.path), index_mtime)),
    )
}

fn entry_changed(e: &Entry, file: &Path, index_mtime: std::time::SystemTime) -> bool {
    use std::os::unix::fs::MetadataExt;
    if e.assume_valid {
        return false;
    }
    if e.stage != 0 {
        return true;
    }
    let Ok(meta) = std::fs::symlink_metadata(file) else {
        return true;
    };
    // Sizes are kept modulo 2³² in the index.
    if (meta.size() & 0xffff_ffff) as u32 != e.size {
        return true;
    }
    let is_link = e.mode & 0o170000 == 0o120000;
    if is_link != meta.file_type().is_symlink() {
        return true;
    }
    if !is_link && (e.mode & 0o100 != 0) != (meta.mode() & 0o100 != 0) {
        return true;
    }
    let mtime = (
        (meta.mtime() & 0xffff_ffff) as u32,
        (meta.mtime_nsec() & 0xffff_ffff) as u32,
    );
    let racy = meta.modified().is_ok_and(|m| {
        index_mtime
            .duration_since(m)
            .map_or(true, |d| d.as_secs() < 1)
    });
    if mtime == e.mtime && !racy {
        return false;
    }
    let content = if is_link {
        std::fs::read_link(file).map(|t| t.as_os_str().as_encoded_bytes().to_vec())
    } else {
        std::fs::read(file)
    };
    content.map_or(true, |c| blob_hash(&c) != e.hash)
}

/// `git status` over [`SOURCES`] (the fallback where the index cannot be read here).
/// `--no-optional-locks`: a plain `git status` may rewrite .git/index to refresh its stat
/// data, which a read must not do. Without git on PATH the state is not known, and the
/// revision is given as it is.
fn git_status_says_changed(repo: &Path) -> bool {
    std::process::Command::new("git")
        .arg("-C")
        .arg(repo)
        .args([
            "--no-optional-locks",
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
        ])
        .args(SOURCES)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    fn git(dir: &Path, args: &[&str]) {
        let ok = Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(["-c", "user.name=t", "-c", "user.email=t@t"])
            .args(args)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "git {args:?}");
    }

    fn has_git() -> bool {
        Command::new("git").arg("--version").output().is_ok()
    }

    #[test]
    fn blob_hash_is_gits() {
        // `printf 'hello\n' | git hash-object --stdin`
        let want = "ce013625030ba8dba906f756967f9e9ca394464a";
        let got: String = blob_hash(b"hello\n")
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(got, want);
    }

    /// The index read here agrees with `git status` on a real repository: clean after a
    /// commit, dirty after an edit of a source (also one of the same size written in the same
    /// second, which only the content hash tells), clean again after a touch without a change,
    /// and not dirty for an edit outside the sources.
    #[test]
    fn the_index_tells_what_git_status_tells() {
        if !has_git() {
            eprintln!("skipped: no git on PATH");
            return;
        }
        let dir = std::env::temp_dir().join(format!("simple-git-index-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("src")).unwrap();
        std::fs::write(dir.join("src/lib.rs"), "fn a() {}\n").unwrap();
        std::fs::write(dir.join("Cargo.toml"), "[package]\n").unwrap();
        std::fs::write(dir.join("README.md"), "hello\n").unwrap();
        git(&dir, &["init", "-q"]);
        git(&dir, &["add", "."]);
        git(&dir, &["commit", "-q", "-m", "one"]);
        let head = GitDir::find(&dir).unwrap().head_commit().unwrap();
        assert_eq!(revision(&dir), head, "clean after the commit");

        std::fs::write(dir.join("src/lib.rs"), "fn b() {}\n").unwrap();
        assert_eq!(
            revision(&dir),
            format!("{head}-dirty"),
            "an edit of the same size"
        );
        std::fs::write(dir.join("src/lib.rs"), "fn a() {}\n").unwrap();
        assert_eq!(
            revision(&dir),
            head,
            "written back: the content is the index's"
        );

        std::fs::write(dir.join("README.md"), "changed, and longer\n").unwrap();
        assert_eq!(revision(&dir), head, "not a source");

        std::fs::remove_file(dir.join("Cargo.toml")).unwrap();
        assert_eq!(revision(&dir), format!("{head}-dirty"), "a source deleted");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn head_is_read_from_a_loose_ref_a_packed_ref_or_a_detached_hash() {
        let dir = std::env::temp_dir().join(format!("simple-git-{}", std::process::id()));
        let git = dir.join(".git");
        std::fs::create_dir_all(git.join("refs/heads")).unwrap();
        let head = || GitDir::find(&dir).and_then(|g| g.head_commit());
        let a = "0123456789abcdef0123456789abcdef01234567";
        let b = "89abcdef0123456789abcdef0123456789abcdef";
        std::fs::write(git.join("HEAD"), "ref: refs/heads/main\n").unwrap();
        std::fs::write(git.join("refs/heads/main"), format!("{a}\n")).unwrap();
        assert_eq!(head().as_deref(), Some(a));
        std::fs::remove_file(git.join("refs/heads/main")).unwrap();
        std::fs::write(
            git.join("packed-refs"),
            format!("# pack-refs with: peeled\n{b} refs/heads/main\n"),
        )
        .unwrap();
        assert_eq!(head().as_deref(), Some(b));
        std::fs::write(git.join("HEAD"), format!("{a}\n")).unwrap();
        assert_eq!(head().as_deref(), Some(a));
        std::fs::write(git.join("HEAD"), "ref: refs/heads/gone\n").unwrap();
        assert_eq!(head(), None);
        assert!(GitDir::find(&dir.join("nothing")).is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_truncated_or_foreign_index_is_not_read() {
        assert_eq!(parse_index(b"DIRC\0\0\0\x02\0\0\0\x01"), None);
        assert_eq!(parse_index(b"DIRC\0\0\0\x04\0\0\0\0"), None);
        assert_eq!(parse_index(b"JUNK"), None);
        assert_eq!(parse_index(b"DIRC\0\0\0\x02\0\0\0\0"), Some(vec![]));
    }
}
