//! `simple reproduce`: the same bytes for any --jobs, for shards merged, and for a run killed
//! halfway and resumed (every file except run.log, the timings).

mod common;

use common::{scratch, simple};

use std::path::Path;
use std::time::{Duration, Instant};

fn reproduce(out: &Path, extra: &[&str]) {
    let o = simple()
        .args(["reproduce", "--quick", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every output file below `dir` (fragments and run.log excluded), relative path → bytes.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                if !rel.starts_with(".units") {
                    stack.push(p);
                }
            } else if rel != "run.log" {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The run every other is compared with: `--quick --jobs 1`, made once for the whole test
/// binary (each quick run is about a CPU-minute and a half; the comparisons used to make their
/// own).
fn reference() -> &'static Path {
    static REFERENCE: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = scratch("reference");
        reproduce(&dir, &["--jobs", "1"]);
        dir
    })
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (outputs(a), outputs(b));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "different files");
    assert!(x.len() >= 20, "only {} files", x.len());
    for ((n, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{n} differs");
    }
}

/// Two shards, each run with 2 jobs, merged, give the bytes of the whole run with 1 job: one
/// comparison for both the thread count and the shard split (a quick run is about a CPU-minute
/// and a half, so each comparison of its own cost CI minutes).
#[test]
fn shards_run_with_2_jobs_and_merged_equal_the_full_run_with_1() {
    let (full, s0, s1, merged) = (reference(), scratch("s0"), scratch("s1"), scratch("merged"));
    reproduce(&s0, &["--shard", "0/2", "--jobs", "2"]);
    reproduce(&s1, &["--shard", "1/2", "--jobs", "2"]);
    // A shard alone cannot finish the rollouts: its units interleave with the other shard's.
    assert!(!s0.join("rollouts/summary.csv").exists());
    let o = simple()
        .arg("merge")
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_same(full, &merged);
    assert!(full.join("README.md").is_file() && full.join("rollouts/rollouts.png").is_file());
    // One shard is not enough to merge.
    let o = simple()
        .arg("merge")
        .arg(&s0)
        .arg("--out")
        .arg(scratch("half"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    for d in [s0, s1, merged] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_killed_run_resumes_to_the_same_bytes() {
    let (full, killed) = (reference(), scratch("killed"));
    let mut child = simple()
        .args(["reproduce", "--quick", "--jobs", "1", "--out"])
        .arg(&killed)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL) once a few units are done, long before the end.
    let fragments = killed.join(".units/controller_checks");
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let n = std::fs::read_dir(&fragments).map_or(0, |d| d.count());
        if n >= 2 || Instant::now() > deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("rollouts/summary.csv").exists(),
        "the run finished before it was killed"
    );
    // A file that an earlier run left in a study's folder does not survive the rerun: each
    // study's folder is replaced as a whole.
    std::fs::create_dir_all(killed.join("controller_checks")).unwrap();
    std::fs::write(killed.join("controller_checks/stale_check.csv"), "old").unwrap();
    reproduce(&killed, &["--jobs", "1", "--resume"]);
    assert_same(full, &killed);
    // No temporary file is left anywhere.
    let mut stack = vec![killed.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".tmp-"), "left behind: {name}");
            if e.path().is_dir() {
                stack.push(e.path());
            }
        }
    }
    std::fs::remove_dir_all(killed).unwrap();
}

#[test]
fn bad_arguments_exit_2() {
    for args in [
        vec!["--shard", "3/2"],
        vec!["--shard", "1/0"],
        vec!["--shard", "x"],
        vec!["--jobs", "0"],
    ] {
        let o = simple()
            .args(["reproduce", "--quick", "--out"])
            .arg(scratch("bad"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    let o = simple()
        .args(["reproduce", "--quick", "--out", "/proc/simple-cannot-write"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write"));
}
