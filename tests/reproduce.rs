//! `simple reproduce`: the same bytes for any --jobs, for shards merged, and for a run killed
//! halfway and resumed (every file except run.log, the timings).

mod common;

use common::{ok, scratch, simple};

use std::path::Path;
use std::time::{Duration, Instant};

/// A quick run into `out`, which must succeed.
fn reproduce(out: &Path, extra: &[&str]) {
    ok(simple()
        .args(["reproduce", "--quick", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap());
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
/// runs compared with it use one. Into `SIMPLE_TEST_KEEP_QUICK_RUN` if it is set (and kept
/// there): CI's Slurm test (`scripts/test-slurm`) then compares its array with this run
/// instead of making the same one again.
fn reference() -> &'static Path {
    static REFERENCE: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = match std::env::var_os("SIMPLE_TEST_KEEP_QUICK_RUN") {
            Some(d) => {
                let d = std::path::PathBuf::from(d);
                let _ = std::fs::remove_dir_all(&d);
                d
            }
            None => scratch("reference"),
        };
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

/// Two shards, each run with 1 job (side by side), the first killed (SIGKILL) after a few
/// units and resumed, merged, give the bytes of the whole run with 2 jobs: one comparison for
/// the thread count, the shard split and a killed run's resumption (a quick run is about a
/// CPU-minute and a half, so each comparison of its own cost CI minutes; the killed run is
/// half of one).
#[test]
fn shards_run_with_1_job_one_killed_and_resumed_merged_equal_the_full_run_with_2() {
    let (full, s0, s1, merged) = (reference(), scratch("s0"), scratch("s1"), scratch("merged"));
    let spawn = |dir: &Path, shard: &str, stderr: std::process::Stdio| {
        simple()
            .args([
                "reproduce",
                "--quick",
                "--jobs",
                "1",
                "--shard",
                shard,
                "--out",
            ])
            .arg(dir)
            .stdout(std::process::Stdio::null())
            .stderr(stderr)
            .spawn()
            .unwrap()
    };
    let mut killed = spawn(&s0, "0/2", std::process::Stdio::null());
    let other = spawn(&s1, "1/2", std::process::Stdio::piped());
    // Kill shard 0 once two of its units are done, long before its end (the longest first:
    // the user studies' trials, a few seconds each).
    let units = s0.join(".units");
    let fragments = || -> usize {
        let study_dirs = std::fs::read_dir(&units).into_iter().flatten().flatten();
        study_dirs
            .filter_map(|d| std::fs::read_dir(d.path()).ok())
            .flat_map(|f| f.flatten())
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.ends_with(".json") && !name.contains(".tmp-")
            })
            .count()
    };
    let deadline = Instant::now() + Duration::from_secs(120);
    while fragments() < 2 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    killed.kill().unwrap();
    let status = killed.wait().unwrap();
    assert_eq!(
        status.code(),
        None,
        "shard 0 ended before it was killed: {status}"
    );
    ok(other.wait_with_output().unwrap());
    reproduce(&s0, &["--shard", "0/2", "--jobs", "1", "--resume"]);
    // A shard alone cannot finish the rollouts: its units interleave with the other shard's.
    assert!(!s0.join("rollouts/summary.csv").exists());
    // A file that an earlier run left in a study's folder does not survive the merge: each
    // study's folder is replaced as a whole.
    std::fs::create_dir_all(merged.join("controller_checks")).unwrap();
    std::fs::write(merged.join("controller_checks/stale_check.csv"), "old").unwrap();
    ok(simple()
        .arg("merge")
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap());
    assert_same(full, &merged);
    assert!(full.join("README.md").is_file() && full.join("rollouts/rollouts.png").is_file());
    // No temporary file is left anywhere.
    for dir in [&s0, &merged] {
        let mut stack = vec![dir.clone()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                assert!(!name.contains(".tmp-"), "left behind: {name}");
                if e.path().is_dir() {
                    stack.push(e.path());
                }
            }
        }
    }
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

/// In `simple reproduce` the studies crate_sync and lerobot simulate each trial once for both
/// (the same configuration but for what only their finishing reads); each alone (`simple run
/// STUDY`) simulates its own: the same files either way, byte for byte, and run.log says
/// which units took another's run.
#[test]
fn a_trial_simulated_once_for_two_studies_gives_each_the_files_of_its_own_run() {
    let full = reference();
    let alone: Vec<(&str, std::path::PathBuf)> = ["crate_sync", "lerobot"]
        .into_iter()
        .map(|s| (s, scratch(&format!("alone-{s}"))))
        .collect();
    let children: Vec<_> = alone
        .iter()
        .map(|(study, dir)| {
            simple()
                .args(["run", study, "--quick", "--jobs", "1", "--out"])
                .arg(dir)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for ((study, dir), child) in alone.iter().zip(children) {
        ok(child.wait_with_output().unwrap());
        let (a, b) = (outputs(dir), outputs(&full.join(study)));
        assert!(a.len() >= 5, "{study}: only {} files", a.len());
        let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b), "{study}: different files");
        for ((n, p), (_, q)) in a.iter().zip(&b) {
            assert!(
                p == q,
                "{study}/{n} differs between the shared run and its own"
            );
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
    let log = std::fs::read_to_string(full.join("run.log")).unwrap();
    let shared: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("lerobot trial-"))
        .collect();
    assert!(!shared.is_empty(), "{log}");
    for l in shared {
        let trial = l.split(' ').nth(1).unwrap();
        assert!(
            l.ends_with(&format!(" (the run of crate_sync/{trial})")),
            "{l}"
        );
    }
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
