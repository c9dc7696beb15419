//! The paper's dual-arm experiments (§V): what each must show, on one trial each (the full
//! 5 × 5 runs are `simple reproduce`'s), and the experiment binaries' contract.

use std::path::PathBuf;
use std::process::Command;

use simple_bimanual::experiment::bimanual::{self, Experiment, RunSize, Scenes};

fn one_trial(e: Experiment, executions: usize) -> bimanual::TrialOutcome {
    let scenes = Scenes::build().unwrap();
    let size = RunSize {
        trials: 1,
        executions,
        ..RunSize::default()
    };
    bimanual::run_trial(e, &scenes, &size, 0).unwrap()
}

#[test]
fn separately_taught_arms_fail_together_until_corrected_then_hold_the_crate() {
    let o = one_trial(Experiment::CrateAsync, 2);
    let t = &o.trial;
    eprintln!("{t:?}");
    // The right arm was demonstrated slower (0.7×): executed together, the left plate
    // reaches the crate first and the crate is not carried to its place.
    let before = t.reach_gap_before_s.unwrap();
    assert!(before > 0.2, "right plate only {before} s after the left");
    assert_eq!(t.uncorrected_success, Some(false));
    assert!(t.uncorrected_error_m.unwrap() > bimanual::SUCCESS_RADIUS_M);
    // After the correction rounds the plates reach it within 0.2 s (issue) of each other.
    let after = t.reach_gap_after_s.unwrap();
    assert!(
        after.abs() < 0.2,
        "still {after} s apart after the corrections"
    );
    assert!(t.sync_rounds.unwrap() >= 1 && t.press_rounds.unwrap() >= 1);
    for e in &o.executions {
        eprintln!("{e:?}");
        assert!(
            e.success,
            "execution {} ended {} m from the reference",
            e.execution, e.error_m
        );
        // Not dropped: the crate was carried (it ends on the table, 0.3 m from its pick).
        assert!(
            (e.final_z_m - 0.14).abs() < 0.01,
            "crate ends at z {}",
            e.final_z_m
        );
        assert!(e.reach_gap_s.unwrap().abs() < 0.2);
        assert!(
            e.max_slip_m < 0.02,
            "the crate slipped {} m in the plates",
            e.max_slip_m
        );
    }
}

#[test]
fn the_reshaped_policy_picks_the_higher_crate_and_places_it_on_the_table() {
    let o = one_trial(Experiment::CrateSync, 1);
    let t = &o.trial;
    eprintln!("{t:?}");
    // The bimanual demonstration, executed coupled in the original scene, places the crate.
    assert_eq!(t.uncorrected_success, Some(true));
    assert!(t.correction_rounds >= 1);
    // The reference (end of the correction) is on the table at the place, not on the support:
    // after the reshaped start the arms followed the original policy.
    let place_x = simple_bimanual::scene::CRATE_PLACE_X;
    assert!(
        (t.reference[0] - place_x).abs() < 0.03,
        "placed at x {}",
        t.reference[0]
    );
    assert!(
        (t.reference[2] - 0.14).abs() < 0.01,
        "placed at z {}",
        t.reference[2]
    );
    for e in &o.executions {
        eprintln!("{e:?}");
        assert!(e.success && (e.final_z_m - 0.14).abs() < 0.01);
    }
}

#[test]
fn the_handover_repeats_when_the_arms_are_dragged_back() {
    let o = one_trial(Experiment::Handover, 2);
    let t = &o.trial;
    eprintln!("{t:?}");
    // Dragged back to the start, away from the demonstration: σ rises and the stiffness
    // falls (eq. 15), and the right arm's time belief jumps back to the start.
    let beta = t.drag_beta_min.unwrap();
    assert!(beta < 0.5, "stiffness only fell to β = {beta}");
    let jump = t.drag_belief_jump_s.unwrap();
    assert!(jump > 10.0, "the time belief moved back only {jump} s");
    assert_eq!(o.executions.len(), 2);
    for e in &o.executions {
        eprintln!("{e:?}");
        assert!(
            e.success,
            "execution {}: {} m from the reference",
            e.execution, e.error_m
        );
    }
    // The second execution's time series begins with the drag.
    let (_, series) = o
        .files
        .iter()
        .find(|(p, _)| p.ends_with("execution_1.csv"))
        .unwrap();
    let header = series.lines().next().unwrap();
    assert!(header.starts_with("t_s,arm,x_m,y_m,z_m,goal_x_m"));
    let k = header.split(',').position(|h| h == "f_ext_n").unwrap();
    let peak = series
        .lines()
        .skip(1)
        .take(400)
        .filter_map(|l| l.split(',').nth(k)?.parse::<f64>().ok())
        .fold(0.0, f64::max);
    assert!(
        peak > 20.0,
        "no drag force at the start of the repetition ({peak} N)"
    );
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("simple-bimanual-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.path().is_dir() {
                stack.push(e.path());
            } else {
                let rel = e.path().strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(e.path()).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn jobs_do_not_change_a_byte_and_bad_input_exits_2() {
    let bin = env!("CARGO_BIN_EXE_crate_sync");
    let (a, b) = (temp("sync-j1"), temp("sync-j2"));
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        let o = Command::new(bin)
            .args([
                "--trials",
                "2",
                "--executions",
                "1",
                "--jobs",
                jobs,
                "--out",
            ])
            .arg(dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.iter().map(|f| &f.0).collect::<Vec<_>>(),
        fb.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (x, y) in fa.iter().zip(&fb) {
        assert!(x.1 == y.1, "{} differs between --jobs 1 and 2", x.0);
    }
    let summary =
        String::from_utf8_lossy(&fa.iter().find(|f| f.0 == "summary.csv").unwrap().1).into_owned();
    assert!(summary.starts_with(
        "experiment,executions,successes,final_err_mean_m,final_err_std_m,paper_mean_m,\
         paper_std_m,correction_rounds_mean\ncrate_sync,2,"
    ));
    assert!(summary.contains(",0.005,0.004,"));
    for args in [
        vec!["--trials", "0"],
        vec!["--log-rate", "0"],
        vec!["--executions", "x"],
        vec!["--out", "/proc/simple-cannot-write/x"],
    ] {
        let o = Command::new(bin).args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn the_log_rate_changes_only_the_time_series() {
    // The teacher plans from the executed path at the policy rate, not from the log.
    let bin = env!("CARGO_BIN_EXE_crate_async");
    let dirs = [temp("rate10"), temp("rate50")];
    for (dir, rate) in dirs.iter().zip(["10", "50"]) {
        let o = Command::new(bin)
            .args([
                "--trials",
                "1",
                "--executions",
                "1",
                "--log-rate",
                rate,
                "--out",
            ])
            .arg(dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for name in ["executions.csv", "trials.csv", "summary.csv"] {
        let a = std::fs::read(dirs[0].join(name)).unwrap();
        let b = std::fs::read(dirs[1].join(name)).unwrap();
        assert!(a == b, "{name} depends on --log-rate");
    }
    let rows = |d: &PathBuf| {
        std::fs::read_to_string(d.join("trial_0/execution_0.csv"))
            .unwrap()
            .lines()
            .count()
    };
    let (slow, fast) = (rows(&dirs[0]), rows(&dirs[1]));
    assert!(
        (fast as f64 / slow as f64 - 5.0).abs() < 0.1,
        "{slow} rows at 10 Hz, {fast} at 50 Hz"
    );
    for d in dirs {
        std::fs::remove_dir_all(d).unwrap();
    }
}
