//! The paper's dual-arm experiments (§V): what each must show, on one trial each (the full
//! 5 × 5 runs are `simple reproduce`'s), and the experiment binaries' contract.

use std::path::PathBuf;
use std::process::Command;

use simple_bimanual::experiment::bimanual::crate_async::CrateAsync;
use simple_bimanual::experiment::bimanual::crate_sync::CrateSync;
use simple_bimanual::experiment::bimanual::handover::Handover;
use simple_bimanual::experiment::bimanual::{self, TrialConfig, TrialOutcome};
use simple_bimanual::experiment::{Plan, Study};
use simple_bimanual::mujoco::Model;
use simple_bimanual::scene::SceneParams;

/// Trial 0 of a dual-arm study with `executions` executions, through the study's own units.
fn one_trial<S, T, Sc>(study: &S, executions: usize) -> TrialOutcome
where
    S: Study<Config = TrialConfig<T, Sc>, Fragment = TrialOutcome>,
{
    let mut config = study.config(&Plan {
        quick: false,
        seed: 0,
        log_rate_hz: 50.0,
    });
    config.protocol.trials = 1;
    config.protocol.executions = executions;
    let context = study.prepare(&config).unwrap();
    study.run_unit(&context, &config, 0).unwrap()
}

/// The object's height above its start when it is halfway from its start to the place x
/// (from execution `j`'s time series), m: a crate carried there is still held up; one pushed
/// or dragged off its support would have fallen. None if it never got halfway.
fn carried_height_m(o: &TrialOutcome, j: usize) -> Option<f64> {
    let path: Vec<[f64; 3]> = o.execution_logs[j]
        .iter()
        .filter_map(|r| r.object)
        .collect();
    let start = path[0];
    let half_x = 0.5 * (start[0] + simple_bimanual::scene::CRATE_PLACE_X - 0.02);
    path.iter()
        .find(|p| p[0] <= half_x)
        .map(|p| p[2] - start[2])
}

#[test]
fn separately_taught_arms_fail_together_until_corrected_then_hold_the_crate() {
    let o = one_trial(&CrateAsync, 2);
    let t = &o.trial;
    eprintln!("{t:?}");
    // The right arm was demonstrated slower (0.7×): executed together, the left plate
    // reaches the crate first and the crate is not carried to its place.
    let before = t.reach_gap_before_s.unwrap();
    assert!(before > 0.2, "right plate only {before} s after the left");
    assert_eq!(t.uncorrected_success, Some(false));
    assert!(t.uncorrected_error_m.unwrap() > bimanual::SUCCESS_RADIUS_M);
    // After the correction rounds the plates reach it within 0.2 s of each other.
    let after = t.reach_gap_after_s.unwrap();
    assert!(
        after.abs() < 0.2,
        "still {after} s apart after the corrections"
    );
    for (j, e) in o.executions.iter().enumerate() {
        eprintln!("{e:?}");
        assert!(
            e.success,
            "execution {} ended {} m from the reference",
            e.execution, e.error_m
        );
        // Carried: halfway to the place it is up by most of the task's 0.15 m lift, and it is
        // set down on the table (z = half its 0.28 m height).
        let up = carried_height_m(&o, j).expect("the crate never got halfway");
        assert!(up > 0.1, "halfway, the crate was only {up} m up");
        assert!(
            (e.final_pos[2] - 0.14).abs() < 0.01,
            "crate ends at z {}",
            e.final_pos[2]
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
    let o = one_trial(&CrateSync, 1);
    let t = &o.trial;
    eprintln!("{t:?}");
    // The bimanual demonstration, executed coupled in the original scene, places the crate.
    assert_eq!(t.uncorrected_success, Some(true));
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
    for (j, e) in o.executions.iter().enumerate() {
        eprintln!("{e:?}");
        assert!(e.success && (e.final_pos[2] - 0.14).abs() < 0.01);
        // Carried from the 0.12 m support: halfway to the place it has not sunk (a crate pushed
        // off the support would be falling or on the table there).
        let up = carried_height_m(&o, j).expect("the crate never got halfway");
        assert!(up > -0.01, "halfway, the crate had sunk {} m", -up);
    }
}

#[test]
fn the_handover_repeats_when_the_arms_are_dragged_back() {
    let o = one_trial(&Handover, 2);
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
    // The reference (where the correction round left the box) is the task's place target.
    let model = Model::from_xml_str(&SceneParams::handover().to_mjcf()).unwrap();
    let mut data = simple_bimanual::mujoco::Data::new(&model).unwrap();
    data.forward().unwrap();
    let place = data.site_pos(model.site("box_place").unwrap());
    let off = ((t.reference[0] - place[0]).powi(2) + (t.reference[1] - place[1]).powi(2)).sqrt();
    assert!(off < 0.05, "the reference is {off} m from the place target");
    // The second execution's time series begins with the drag.
    let peak = o.execution_logs[1]
        .iter()
        .take(400)
        .map(|r| r.f_ext_n)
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
