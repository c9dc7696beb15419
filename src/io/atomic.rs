//! Atomic file writes: a temporary file in the same folder, flushed, then renamed over the
//! target, so that a crash leaves either the old file or the new one, never a torn one.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{RwLock, RwLockWriteGuard};

/// Held shared by every [`write_atomic`] from the creation of its temporary file to the rename,
/// and exclusively by [`stop_writes`]: a signal handler that holds it knows that no temporary
/// file is being written and that none will be created until the process exits.
static WRITES: RwLock<()> = RwLock::new(());

/// Waits for the atomic writes in flight to finish (each is renamed into place) and blocks any
/// new one for as long as the guard lives. For a signal handler that removes the temporary
/// files and exits: without it, a worker could create a temporary file just after the sweep.
pub fn stop_writes() -> RwLockWriteGuard<'static, ()> {
    // The guarded value is `()`: a writer that panicked cannot have left it inconsistent.
    WRITES.write().unwrap_or_else(|e| e.into_inner())
}

/// A failed file operation, with the path it was on.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct IoError {
    /// The file or folder.
    pub path: PathBuf,
    /// What the operating system said.
    #[source]
    pub source: std::io::Error,
}

impl IoError {
    /// Attaches `path` to an operating-system error.
    pub fn new(path: &Path, source: std::io::Error) -> IoError {
        IoError {
            path: path.to_owned(),
            source,
        }
    }
}

/// The marker in the names of temporary files: `.<name>.tmp-<pid>`.
const TMP_MARK: &str = ".tmp-";

/// Writes `bytes` to `path` atomically: into `.<name>.tmp-<pid>` in the same folder, synced to
/// disk, then renamed over `path`. On failure the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| IoError::new(path, std::io::Error::other("the path has no file name")))?;
    let tmp = dir.join(format!(
        ".{}{TMP_MARK}{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let _writing = WRITES.read().unwrap_or_else(|e| e.into_inner());
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| IoError::new(path, e))
}

/// Removes, under `dir` and its sub-folders, what a killed writer left: temporary files
/// (`.<name>.tmp-<pid>`) and the staging or old folders of [`replace_dir`], so that no
/// partial file remains.
pub fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if name.starts_with('.') && (name.contains(TMP_MARK) || name.contains(".old-")) {
                let _ = std::fs::remove_dir_all(&path);
            } else {
                remove_stale_temporaries(&path);
            }
        } else if (name.starts_with('.') && name.contains(TMP_MARK)) || name.contains(".npz.tmp-") {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// Writes a whole folder at once: `fill` writes into a fresh hidden sibling of `out`, which
/// then replaces `out`. An interrupted or failed write leaves the previous `out` in place.
pub fn replace_dir<E: From<IoError>>(
    out: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let staging = parent.join(format!(".{name}{TMP_MARK}{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    std::fs::create_dir_all(&staging).map_err(|e| IoError::new(&staging, e))?;
    if let Err(e) = fill(&staging) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    let had_old = out.exists();
    if had_old {
        std::fs::rename(out, &old).map_err(|e| IoError::new(out, e))?;
    }
    std::fs::rename(&staging, out).map_err(|e| IoError::new(out, e))?;
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("simple-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.csv");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.csv"]);
        // A temporary left by a killed writer is removed; the file stays.
        std::fs::write(dir.join(".b.csv.tmp-999"), b"half").unwrap();
        remove_stale_temporaries(&dir);
        assert!(!dir.join(".b.csv.tmp-999").exists() && path.exists());
        // Into a folder that does not exist: an error naming the path.
        let err = write_atomic(&dir.join("no/such/dir/x"), b"").unwrap_err();
        assert!(err.to_string().contains("no/such/dir/x"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
