//! Files, lowest floor: atomic writes that never leave a half-written file, CSV records whose
//! header (with units) and cells come from one schema, number formatting, JSON, manifests,
//! the LeRobotDataset format (`lerobot`),
//! video through ffmpeg, a reader with caps for text files from users, and where a unit of
//! work spends its time (`profile`).

mod atomic;
pub mod csv;
mod git;
pub mod json;
pub mod layered;
pub mod lerobot;
mod limited;
mod manifest;
pub mod number;
pub mod profile;
pub mod video;

pub use atomic::{remove_stale_temporaries, replace_dir, stop_writes, write_atomic, IoError};
pub use limited::{LimitedRead, ReadLimits};
pub use manifest::{git_revision, write_manifest, write_manifest_about, Manifest};

/// The process's peak resident memory so far (VmHWM of /proc/self/status), bytes; None where
/// that file does not exist.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
