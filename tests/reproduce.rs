//! `simple reproduce`: the same bytes for any --jobs, for shards merged, and for a run killed
//! halfway and resumed (every file except run.log, the timings).

mod common;

use common::{scratch, simple};

use std::path::Path;
use std::time::{Duration, Instant};

fn reproduce(out: &Path, extra: &[&str]) {
    reproduce_all(&[(out, extra)]);
}

/// Quick runs side by side (one process each), every one of which must succeed.
fn reproduce_all(runs: &[(&Path, &[&str])]) {
    let children: Vec<_> = runs
        .iter()
        .map(|(out, extra)| {
            simple()
                .args(["reproduce", "--quick", "--out"])
                .arg(out)
                .args(*extra)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for ((_, extra), child) in runs.iter().zip(children) {
        let o = child.wait_with_output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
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

/// The run every other is compared with: `--quick --jobs 2`, made once for the whole test
/// binary (each quick run is about a CPU-minute and a half; the comparisons used to make their
/// own). Two jobs, so that it keeps both cores busy while the other tests wait for it; the
/// runs compared with it use one.
fn reference() -> &'static Path {
    static REFERENCE: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = scratch("reference");
        reproduce(&dir, &["--jobs", "2"]);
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

/// Two shards, each run with 1 job (side by side), merged, give the bytes of the whole run
/// with 2 jobs: one comparison for both the thread count and the shard split (a quick run is
/// about a CPU-minute and a half, so each comparison of its own cost CI minutes).
#[test]
fn shards_run_with_1_job_and_merged_equal_the_full_run_with_2() {
    let (full, s0, s1, merged) = (reference(), scratch("s0"), scratch("s1"), scratch("merged"));
    reproduce_all(&[
        (&s0, &["--shard", "0/2", "--jobs", "1"]),
        (&s1, &["--shard", "1/2", "--jobs", "1"]),
    ]);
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

/// The numbers of a `run.log` line's split: physics, control, policy, render and rest, s.
fn split(line: &str) -> Option<[f64; 5]> {
    let inner = line.split_once(" s (")?.1.strip_suffix(')')?;
    let mut v = [0.0; 5];
    for (k, (part, name)) in inner
        .split(", ")
        .zip(["physics", "control", "policy", "render", "rest"])
        .enumerate()
    {
        v[k] = part
            .strip_prefix(name)?
            .trim()
            .strip_suffix(" s")?
            .parse()
            .ok()?;
    }
    Some(v)
}

/// `run.log` splits every unit's time: a dual-arm trial spends some of it in MuJoCo's physics,
/// some in the control cycle around it and some in its policies, and its phases add up to no
/// more than its wall time; the rollouts (the 2-D GGP alone, no MuJoCo) spend nothing in
/// those phases, so the split is where the time went, not a share handed out. The studies'
/// finishing is timed after the units, trial 0's video as rendering.
#[test]
fn run_log_splits_each_units_time_into_physics_control_policy_render_and_rest() {
    let log = std::fs::read_to_string(reference().join("run.log")).unwrap();
    let units: Vec<(&str, f64, [f64; 5])> = log
        .lines()
        .filter_map(|l| {
            let mut w = l.split(' ');
            let (study, _unit, secs) = (w.next()?, w.next()?, w.next()?.parse().ok()?);
            Some((study, secs, split(l)?))
        })
        .collect();
    let trials: Vec<_> = units.iter().filter(|u| u.0 == "crate_sync").collect();
    assert!(!trials.is_empty(), "{log}");
    for (_, secs, [physics, control, policy, render, rest]) in &trials {
        assert!(*physics > 0.0 && *control > 0.0 && *policy > 0.0, "{log}");
        // Each number is rounded to the millisecond.
        assert!(
            physics + control + policy + render + rest <= secs + 0.003,
            "{log}"
        );
        assert!(
            physics + control + policy + render <= secs + 0.0025,
            "{log}"
        );
    }
    let rollouts: Vec<_> = units.iter().filter(|u| u.0 == "rollouts").collect();
    assert!(!rollouts.is_empty(), "{log}");
    assert!(rollouts.iter().all(|u| u.2[..4] == [0.0; 4]), "{log}");
    // The per-study totals, and the finishing of a study with a video.
    assert!(
        log.lines().any(|l| l.starts_with("study crate_sync: ")),
        "{log}"
    );
    let finish = log
        .lines()
        .find(|l| l.starts_with("finish crate_sync "))
        .unwrap_or_else(|| panic!("no finishing line: {log}"));
    let f = split(finish).unwrap();
    assert!(f[3] > 0.0, "{finish}");
}
