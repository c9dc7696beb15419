//! Faults a batch must survive (issue 17): a unit whose simulation diverges does not sink the
//! batch (it is recorded in `failures.csv`, the rest completes, the outputs name what is
//! missing, the exit code is 3 and `--resume` retries only it); and a full disk stops the run
//! with a clear error naming the folder, leaves every fragment whole or absent, and
//! `--resume` after space is freed ends with the bytes of a run that never ran out.

mod common;

use common::{scratch_dir, simple, text};

use std::path::{Path, PathBuf};
use std::process::Command;

/// Every file below `dir` (relative path → bytes), except the ones that record the run
/// rather than its results (`run.log`, manifests, which carry timings and the wall clock).
fn results(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if !rel.ends_with("run.log") && !rel.ends_with("manifest.json") {
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Every fragment below `dir/.units` and whether it is whole JSON; and every temporary file.
fn fragments_and_temporaries(dir: &Path) -> (Vec<(String, bool)>, Vec<String>) {
    let (mut frags, mut tmps) = (Vec::new(), Vec::new());
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.contains(".tmp-") || name.contains(".old-") {
                tmps.push(p.display().to_string());
            }
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "json")
                && p.components().any(|c| c.as_os_str() == ".units")
                && name != "plan.json"
            {
                let bytes = std::fs::read(&p).unwrap();
                let whole = serde_json::from_slice::<serde_json::Value>(&bytes).is_ok();
                frags.push((p.display().to_string(), whole));
            }
        }
    }
    (frags, tmps)
}

/// One variant of a small crate_sync sweep has a teacher's hand with an absurd damping
/// (10⁸ N·s/m, force bound lifted): the explicit spring-damper makes qacc blow up, MuJoCo
/// raises its bad-qacc warning and the unit fails as diverged. The other variant is the
/// default hand (its 100 N·s/m and its 50 N bound) and must finish. The bound is lifted for
/// the diverging hand only: a hand pushing without one is no person, and the default hand's
/// correction with it knocks the crate over.
const DIVERGING_SWEEP: &str = r#"
study = "crate_sync"
seeds = [0]

[base]
protocol.trials = 1
protocol.executions = 1
protocol.max_rounds = 1
protocol.time_series = false

[zip]
"teacher.hand_damping_ns_per_m" = [100.0, 1e8]
"teacher.force_max_n" = [50.0, 1e12]
"#;

#[test]
fn a_diverging_unit_is_recorded_the_rest_completes_and_resume_retries_only_it() {
    let dir = scratch_dir("diverge");
    let spec = dir.join("diverge.toml");
    std::fs::write(&spec, DIVERGING_SWEEP).unwrap();
    let out = dir.join("out");
    let o = simple()
        .args(["sweep", spec.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let said = text(&o);
    assert_eq!(
        o.status.code(),
        Some(3),
        "exit code of an incomplete batch: {said}"
    );
    assert!(
        said.contains("failures.csv") && said.contains("unstable"),
        "{said}"
    );

    // failures.csv: exactly the diverging unit, with its kind and MuJoCo's reason.
    let failures = std::fs::read_to_string(out.join("failures.csv")).unwrap();
    let lines: Vec<&str> = failures.lines().collect();
    assert_eq!(lines[0], "job,unit,kind,run_time_s,error");
    assert_eq!(lines.len(), 2, "one failed unit: {failures}");
    assert!(
        lines[1].starts_with("v001-s0,trial-00,diverged,"),
        "{failures}"
    );
    assert!(lines[1].contains("bad number in qacc"), "{failures}");

    // The other variant completed: its execution is in runs.csv and it placed the crate.
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = runs
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r[col("variant")] == "v000"), "{runs}");
    assert!(
        rows.iter().all(|r| r[col("success")] == "true"),
        "the default hand's variant succeeds: {runs}"
    );
    // The sweep's outputs say what is missing.
    let missing = std::fs::read_to_string(out.join("missing_units.csv")).unwrap();
    assert_eq!(missing.lines().count(), 2, "{missing}");
    assert!(missing
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("v001,100000000,1000000000000,0,trial-00,diverged"));
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("| v001 | 100000000 | 1000000000000 | failed"),
        "{readme}"
    );
    assert!(
        readme.contains("**Incomplete**: 1 units failed"),
        "{readme}"
    );
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.contains("v001-s0 trial-00") && log.contains("FAILED (diverged)"),
        "{log}"
    );

    // --resume reruns the failed unit only: the finished one's fragment is not touched.
    let kept = out.join(".units/v000-s0/trial-00.json");
    let before = (
        std::fs::read(&kept).unwrap(),
        kept.metadata().unwrap().modified().unwrap(),
    );
    let o = simple()
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--jobs",
            "2",
            "--resume",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let said = text(&o);
    assert_eq!(o.status.code(), Some(3), "it diverges again: {said}");
    assert!(said.contains("ran 1 units (1 already done)"), "{said}");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        !log.contains("v000-s0"),
        "the finished unit was not rerun: {log}"
    );
    assert!(log.contains("v001-s0 trial-00"), "{log}");
    let after = (
        std::fs::read(&kept).unwrap(),
        kept.metadata().unwrap().modified().unwrap(),
    );
    assert_eq!(before, after);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A rollouts sweep whose fragments (about 170 kB each) outgrow a small filesystem.
const ROLLOUT_SWEEP: &str = r#"
study = "rollouts"
seeds = [0, 1, 2, 3, 4, 5, 6, 7]

[base]
rollouts = 40

[grid]
"noise_std" = [0.005]
"#;

/// Unmounts the test's tmpfs however the test ends.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

#[test]
#[cfg_attr(
    not(built_as_root),
    ignore = "mounting a size-limited tmpfs needs root (CI runs as root)"
)]
fn a_full_disk_stops_the_run_cleanly_and_resume_after_freeing_space_gives_the_same_bytes() {
    assert!(
        is_root(),
        "this test binary was built as root but runs as another user, and mounting a tmpfs \
         needs root: run it as root, or rebuild as this user (`touch build.rs`) to have it ignored"
    );
    let dir = scratch_dir("disk");
    let spec = dir.join("rollouts.toml");
    std::fs::write(&spec, ROLLOUT_SWEEP).unwrap();

    // The run that never runs out, on the ordinary disk.
    let reference = dir.join("reference");
    let o = simple()
        .args(["sweep", spec.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&reference)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let units: u64 = std::fs::read_dir(reference.join(".units"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_dir())
        .flat_map(|e| std::fs::read_dir(e.path()).unwrap().flatten())
        .map(|f| f.metadata().unwrap().len())
        .sum();

    // A filesystem with room for about a third of the fragments.
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    let size = units / 3;
    let st = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(&small)
        .status()
        .unwrap();
    assert!(st.success(), "mount a {size}-byte tmpfs");
    let _mount = Mount(small.clone());
    let out = small.join("out");
    let o = simple()
        .args(["sweep", spec.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let said = text(&o);
    assert_eq!(o.status.code(), Some(1), "{said}");
    assert!(
        said.contains(&format!("{}: no space left", out.display())),
        "the error names the folder: {said}"
    );
    let (frags, tmps) = fragments_and_temporaries(&out);
    assert!(tmps.is_empty(), "no temporary file is left: {tmps:?}");
    let all = fragments_and_temporaries(&reference).0.len();
    assert!(
        !frags.is_empty() && frags.len() < all,
        "some of the {all} fragments fit, not all: {frags:?}"
    );
    assert!(
        frags.iter().all(|(_, whole)| *whole),
        "every fragment is whole: {frags:?}"
    );
    eprintln!(
        "full disk: {} of {all} fragments fit in a {size}-byte tmpfs; the run said: {}",
        frags.len(),
        said.trim()
    );
    assert!(
        !out.join("runs.csv").exists(),
        "no table of a partial sweep"
    );
    assert!(
        !out.join("failures.csv").exists(),
        "a full disk is not a unit's failure"
    );

    // Free space (grow the filesystem), resume: the bytes of the run that never ran out.
    let st = Command::new("mount")
        .args(["-o", &format!("remount,size={}", units * 4), "tmpfs"])
        .arg(&small)
        .status()
        .unwrap();
    assert!(st.success());
    let o = simple()
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--jobs",
            "2",
            "--resume",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    assert!(
        said.contains(&format!("({} already done)", frags.len())),
        "only the missing units ran: {said}"
    );
    assert_eq!(results(&out), results(&reference));
    drop(_mount);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Sizes no run needs are refused before anything is allocated for them: a billion trials
/// once asked for 24 GB of unit names and aborted; a 1e300 s execution would never end; a
/// sweep of 160,000 variants is over the cap of 100,000 runs.
#[test]
fn absurd_sizes_are_refused_as_bad_input_naming_the_key() {
    let dir = scratch_dir("sizes");
    for (set, key) in [
        ("protocol.trials=1000000000", "protocol.trials"),
        ("protocol.executions=5000", "protocol.executions"),
        ("execution.extra_time_s=1e300", "execution.extra_time_s"),
        (
            "execution.max_duration_factor=-1",
            "execution.max_duration_factor",
        ),
    ] {
        let o = simple()
            .args(["run", "crate_sync", "--set", set, "--out"])
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let said = text(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {said}");
        assert!(said.contains(&format!("`{key}`")), "{set}: {said}");
    }
    let o = simple()
        .args(["run", "rollouts", "--set", "rollouts=1000000000", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let values = (1..=400)
        .map(|k| k.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let spec = dir.join("big.toml");
    std::fs::write(
        &spec,
        format!(
            "study = \"rollouts\"\nseeds = [0]\n[grid]\nnoise_std = [{values}]\n\
             \"policy.lambda_time_s\" = [{values}]\n"
        ),
    )
    .unwrap();
    let o = simple()
        .args(["sweep", spec.to_str().unwrap(), "--out"])
        .arg(dir.join("sw"))
        .output()
        .unwrap();
    let said = text(&o);
    assert_eq!(o.status.code(), Some(2), "{said}");
    assert!(said.contains("more than 100000 runs"), "{said}");
    assert!(
        !dir.join("out").exists() && !dir.join("sw").exists(),
        "nothing written"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
