//! Where a dataset comes from and what is refused: a study folder's kept runs exported by
//! `simple export lerobot` and the study `lerobot` (results/lerobot/) give the same files;
//! a run logged below the frame rate, a camera the scene lacks, a folder that holds no run,
//! an unknown kind and an --out that holds something else exit 2 and write nothing; an
//! export that fails while writing leaves the earlier dataset as it was and no staging
//! folder.

mod common;

use common::{ok, run, simple};

use std::path::Path;

use common::lerobot::{json, names, read, rows, vector};
use simple_bimanual::execution::replay::read_trajectory_csv;
use simple_bimanual::robot::Side;

fn export(runs: &[&Path], out: &Path, fps: u32, extra: &[&str]) -> std::process::Output {
    run(simple()
        .args(["export", "lerobot"])
        .args(runs)
        .arg("--out")
        .arg(out)
        .args(["--fps", &fps.to_string()])
        .args(extra))
}

#[test]
fn bad_inputs_exit_2_and_a_failed_export_leaves_nothing_behind() {
    let dir = common::scratch_dir("bad");
    let scene = common::repo_path("models/dual_panda.xml");
    let rec = common::recordings_dir();
    let slow = dir.join("slow");
    ok(run(simple()
        .arg("execute")
        .arg(&scene)
        .arg(format!(
            "--demo=right={}",
            rec.join("panda_right_last.npz").display()
        ))
        .args(["--log-rate", "10", "--out"])
        .arg(&slow)));
    let out = dir.join("dataset");
    let code = |o: &std::process::Output| {
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };

    // Logged at 10 Hz, exported at 25 fps: refused, saying how to fix it.
    let (c, e) = code(&export(&[&slow], &out, 25, &["--no-video"]));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("--log-rate") && e.contains("10.0 Hz"), "{e}");
    // Logged at 10 Hz but with a gap of a second: refused at 10 fps too (a frame would be
    // more than a log interval from any logged row).
    let gappy = dir.join("gappy");
    std::fs::create_dir_all(&gappy).unwrap();
    for f in ["qpos.csv", "manifest.json"] {
        std::fs::copy(slow.join(f), gappy.join(f)).unwrap();
    }
    let log = std::fs::read_to_string(slow.join("trajectory.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    // Ten instants (two rows each) cut from the middle of the execution phase.
    let first = lines.iter().position(|l| l.contains(",execute,")).unwrap();
    let cut = first + 40;
    let kept: Vec<&str> = lines[..cut]
        .iter()
        .chain(&lines[cut + 20..])
        .copied()
        .collect();
    std::fs::write(gappy.join("trajectory.csv"), kept.join("\n") + "\n").unwrap();
    let before = names(&dir);
    let (c, e) = code(&export(&[&gappy], &out, 10, &["--no-video"]));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("below the export's 10 fps"), "{e}");

    // A camera the scene lacks, a folder that is no run, a kind that does not exist.
    let (c, e) = code(&run(simple()
        .args(["export", "lerobot"])
        .arg(&slow)
        .args([
            "--fps",
            "10",
            "--camera",
            "nowhere",
            "--resolution",
            "64x48",
            "--out",
        ])
        .arg(&out)));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("nowhere"), "{e}");
    let (c, e) = code(&export(
        &[&dir.join("no-such-run")],
        &out,
        10,
        &["--no-video"],
    ));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("neither a run folder"), "{e}");
    let (c, e) = code(&export(
        &[&slow],
        &out,
        10,
        &["--no-video", "--kind", "dance"],
    ));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("\"dance\""), "{e}");
    // An --out that holds something else is not replaced.
    let (c, e) = code(&export(&[&slow], &slow, 10, &["--no-video"]));
    assert_eq!(c, Some(2), "{e}");
    assert!(e.contains("is not an earlier export"), "{e}");
    assert!(slow.join("trajectory.csv").is_file());
    assert_eq!(names(&dir), before, "nothing was written");

    // A valid export, then one that fails while writing (no ffmpeg on PATH): the first
    // dataset stays as it was, and no staging folder is left.
    ok(export(&[&slow], &out, 10, &["--no-video"]));
    let info = std::fs::read(out.join("meta/info.json")).unwrap();
    let o = run(simple()
        .args(["export", "lerobot"])
        .arg(&slow)
        .args(["--fps", "10", "--resolution", "64x48", "--out"])
        .arg(&out)
        .env("PATH", ""));
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("ffmpeg"));
    assert_eq!(std::fs::read(out.join("meta/info.json")).unwrap(), info);
    assert!(!out.join("videos").exists());
    let mut after = before.clone();
    after.push("dataset".to_owned());
    after.sort();
    assert_eq!(names(&dir), after, "no staging folder is left");
    // An earlier export is replaced whole.
    ok(export(&[&slow], &out, 5, &["--no-video"]));
    assert_eq!(json(&out.join("meta/info.json"))["fps"], 5);
    assert_eq!(names(&dir), after);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A study's kept runs exported from its folder, and the study `lerobot` (what `simple
/// reproduce` writes as results/lerobot/), which exports the same crate_sync executions from
/// memory: the same Parquet files and metadata, byte for byte, with the crate's pose as
/// `observation.environment_state` and each episode's verdict.
#[test]
fn a_study_folder_and_the_lerobot_study_give_the_same_dataset() {
    let dir = common::scratch_dir("study");
    let study = dir.join("crate_sync");
    // The lerobot study runs beside the crate_sync study (one simulation each, on a core each).
    let example = dir.join("example");
    let lerobot = simple()
        .args(["run", "lerobot", "--quick", "--jobs", "1", "--out"])
        .arg(&example)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    ok(run(simple()
        .args(["run", "crate_sync", "--quick", "--jobs", "1"])
        .args([
            "--set",
            "protocol.keep_every_run=true",
            "--set",
            "video.enabled=false",
            "--out",
        ])
        .arg(&study)));
    // Every session of the trial is kept, with its kind.
    let runs = names(&study.join("trial_0/runs"));
    for r in [
        "demo_both",
        "demo_check",
        "uncorrected",
        "execution_0",
        "execution_1",
    ] {
        assert!(runs.contains(&r.to_owned()), "{runs:?}");
    }
    let exported = dir.join("exported");
    ok(run(simple()
        .args(["export", "lerobot"])
        .arg(&study)
        .args(["--kind", "execution", "--fps", "5", "--no-video", "--out"])
        .arg(&exported)));
    ok(lerobot.wait_with_output().unwrap());
    for f in [
        "data/chunk-000/file-000.parquet",
        "meta/info.json",
        "meta/stats.json",
        "meta/tasks.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
    ] {
        assert!(
            std::fs::read(exported.join(f)).unwrap() == std::fs::read(example.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let info = json(&example.join("meta/info.json"));
    assert_eq!(info["total_episodes"], 2);
    assert_eq!(
        info["features"]["observation.environment_state"]["shape"][0],
        7
    );
    assert_eq!(
        info["features"]["observation.state"]["shape"][0], 14,
        "plates: no gripper"
    );
    // The crate's pose is the logged object position.
    let (_, data) = read(&example.join("data/chunk-000/file-000.parquet"));
    let log = read_trajectory_csv(&study.join("trial_0/runs/execution_0/trajectory.csv")).unwrap();
    let first = rows(&log, Side::Left)[0];
    let env = vector(&data, "observation.environment_state", 0);
    let logged = first.object.unwrap().map(|v| v as f32);
    assert!(
        (0..3).all(|i| (env[i] - logged[i]).abs() < 6e-5),
        "{env:?} vs {logged:?}"
    );
    // Each episode's verdict is the study's own for that execution (executions.csv).
    let ours = json(&example.join("meta/simple_bimanual.json"));
    let judged: Vec<bool> = common::csv_column(&study.join("executions.csv"), "success")
        .iter()
        .map(|s| s == "true")
        .collect();
    let episodes = ours["episodes"].as_array().unwrap();
    assert_eq!(episodes.len(), judged.len());
    for (e, j) in episodes.iter().zip(judged) {
        assert_eq!(e["kind"], "execution");
        assert_eq!(e["verdict"]["success"], j, "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
