//! File output that never leaves a half-written file behind.

use std::io::Write;
use std::path::Path;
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

/// Writes `bytes` to `path` atomically: into a temporary file in the same folder, flushed to
/// disk, then renamed over `path`. A crash leaves either the old file or the new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other("the path has no file name"))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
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
    result
}

/// The process's peak resident memory so far (VmHWM of /proc/self/status), bytes; None where
/// that file does not exist.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
