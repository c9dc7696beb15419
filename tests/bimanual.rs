//! The paper's dual-arm experiments (§V): what each must show, on one trial each (the full
//! 5 × 5 runs are `simple reproduce`'s), and the experiment binaries' contract.

mod common;

use common::scratch;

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
    trial_with(study, executions, None)
}

/// The task's place target of the crate studies: on the table at the place x (issue 15: success
/// is measured against the task, not against a run).
fn crate_target() -> [f64; 3] {
    [simple_bimanual::scene::CRATE_PLACE_X, 0.0, 0.14]
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Trial 0 with `max_rounds` correction rounds allowed.
fn trial_with_rounds<S, T, Sc>(study: &S, executions: usize, max_rounds: usize) -> TrialOutcome
where
    S: Study<Config = TrialConfig<T, Sc>, Fragment = TrialOutcome>,
{
    trial_with(study, executions, Some(max_rounds))
}

/// Trial 0 with `executions` executions and, if given, `max_rounds` (else the default).
fn trial_with<S, T, Sc>(study: &S, executions: usize, max_rounds: Option<usize>) -> TrialOutcome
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
    if let Some(r) = max_rounds {
        config.protocol.max_rounds = r;
    }
    let context = study.prepare(&config).unwrap();
    study.run_unit(&context, &config, 0).unwrap()
}

/// Trial 0 keeps the runs its video shows, in order: the uncorrected execution, the first
/// correction round (if there was one; named after its behaviours, as its recording) and
/// execution 0; each with one qpos frame per logged instant (two log rows, one per arm), the
/// log starting with the approach.
fn assert_replays(o: &TrialOutcome) {
    let got: Vec<&str> = o.replays.iter().map(|r| r.name.as_str()).collect();
    let mut want = vec!["uncorrected".to_owned()];
    if let Some(kinds) = o
        .trial
        .round_kinds
        .split(';')
        .next()
        .filter(|k| !k.is_empty())
    {
        want.push(format!("correction_1_{kinds}"));
    }
    want.push("execution_0".to_owned());
    assert_eq!(got, want);
    for r in &o.replays {
        assert!(r.frames.len() > 50, "{}: {} frames", r.name, r.frames.len());
        assert_eq!(2 * r.frames.len(), r.log.len(), "{}", r.name);
        for (f, rows) in r.frames.iter().zip(r.log.chunks(2)) {
            assert!(rows.iter().all(|row| row.t_s == f.t_s), "{}", r.name);
        }
        assert_eq!(
            r.log[0].phase,
            simple_bimanual::execution::Phase::Approach,
            "{}",
            r.name
        );
    }
}

#[test]
fn separately_taught_arms_fail_together_and_holding_the_early_arm_brings_them_into_step() {
    // The mechanism, with the ideal observer and the 8 cm grip of the earlier versions (the
    // person of the default configuration is below).
    let mut config = CrateAsync.config(&Plan {
        quick: false,
        seed: 0,
        log_rate_hz: 50.0,
    });
    config.protocol.trials = 1;
    config.protocol.executions = 1;
    config.people.ideal = true;
    config.task.hold_near_m = [0.08, 0.08];
    let context = CrateAsync.prepare(&config).unwrap();
    let o = CrateAsync.run_unit(&context, &config, 0).unwrap();
    let t = &o.trial;
    eprintln!("{t:?}");
    assert_replays(&o);
    // The negative control: the right arm was demonstrated slower (0.7×); executed together
    // the left plate reaches the crate well before the right and the crate is not carried
    // to its place.
    assert!(!t.control_success, "the uncorrected execution succeeded");
    let before = t.control_arrival_gap_s.unwrap();
    assert!(before > 0.5, "right plate only {before} s after the left");
    assert!(t.control_error_m > bimanual::SUCCESS_RADIUS_M);
    assert!(t.control_failures.contains("out_of_step"));
    // A correction round happened because of that failure, and the teacher kept the plates in
    // step (the timing alone: one concern per round, as the paper's person).
    assert!(t.correction_rounds >= 2, "{}", t.round_kinds);
    assert!(t.round_triggers.starts_with("out_of_step"));
    let kinds: Vec<&str> = t.round_kinds.split(';').collect();
    assert_eq!(kinds[0], "keep_in_step");
    // The grip comes in a later round, because the crate was still not held, and alone.
    let press = kinds
        .iter()
        .position(|k| *k == "press_inward")
        .expect("a press round");
    let triggers: Vec<&str> = t.round_triggers.split(';').collect();
    assert!(
        !triggers[press].contains("out_of_step") && triggers[press].contains("not_lifted"),
        "the press round came after {}",
        triggers[press]
    );
    // Held before the crate until the other arm caught up, the arms now arrive in step.
    let after = t.arrival_gap_after_s.unwrap();
    assert!(
        after.abs() < 0.5,
        "still {after} s apart after the corrections"
    );
    // Every execution is judged against the task's target: the record says what failed; the
    // synchronised and pressed policy lifts the crate and puts it down at the target.
    for e in &o.executions {
        eprintln!("{e:?}");
        assert_eq!(e.success, e.failures.is_empty());
        assert!((e.error_m - dist(&e.final_pos, &crate_target())).abs() < 1e-9);
        assert!(
            e.success,
            "execution {} failed: {} ({} m from the target)",
            e.execution, e.failures, e.error_m
        );
        assert!(e.max_slip_m < 0.002, "the crate slid {} m", e.max_slip_m);
    }
}

#[test]
fn a_persons_late_grip_is_made_and_counted_but_leaves_the_plates_out_of_step() {
    // The default person (late by their reaction time and look, off by their perception
    // error) makes their keep-in-step corrections, and their time is counted; but, checked
    // from fresh put-downs (rounds::PutDowns), the corrected policy's plates still arrive more
    // than the 0.5 s tolerance apart: the measured limit of crate_async with a person (0/25 in
    // the default run, README "Why crate_async fails with a person"). The ideal observer's
    // grip does bring them into step (`separately_taught_arms_fail_together_and_holding_the_early_arm_brings_them_into_step`,
    // its control); a fix of the person's
    // synchronisation shows here first.
    let o = one_trial(&CrateAsync, 1);
    let t = &o.trial;
    eprintln!("{t:?}");
    let person = o.person.expect("a person");
    assert!(person.reaction_s >= 0.18 && person.look_s >= 0.2);
    assert!(t.round_kinds.starts_with("keep_in_step"));
    assert!(t.control_arrival_gap_s.unwrap().abs() > 0.5);
    let after = t.arrival_gap_after_s.unwrap();
    assert!(
        t.capped && after.abs() > 0.5,
        "the person's corrections brought the plates into step ({after} s apart): update the README and this test"
    );
    // Their time is counted: hands on the arms in the demonstrations and rounds, and watched
    // from the first demonstration to the last check, which is longer.
    assert!(o.person_time.hands_on_s > 5.0);
    assert!(o.person_time.watched_s > o.person_time.hands_on_s);
}

#[test]
fn the_original_policy_fails_on_the_higher_crate_and_one_reshaping_round_fixes_it() {
    let o = one_trial(&CrateSync, 2);
    let t = &o.trial;
    eprintln!("{t:?}");
    assert_replays(&o);
    // The demonstration works where it was taught: the crate on the table ends at the target.
    assert!(t.demo_check_error_m.unwrap() < bimanual::SUCCESS_RADIUS_M);
    // The negative control: the same policy with the crate on its 0.25 m support fails (its
    // plates pass below the crate).
    assert!(
        !t.control_success,
        "the original policy picked the higher crate"
    );
    assert!(t.control_error_m > bimanual::SUCCESS_RADIUS_M);
    // Corrected because it failed; the reference (the end of the correction round) is on the
    // table at the target, upright: not wherever the correction happened to leave it.
    assert!(t.correction_rounds >= 1 && !t.capped);
    assert!(t.round_kinds.starts_with("keep_above"));
    let off = dist(&t.reference, &crate_target());
    assert!(off < 0.05, "the reference is {off} m from the target");
    assert!(t.reference_tilt_deg < 10.0);
    for e in &o.executions {
        eprintln!("{e:?}");
        assert!(
            e.success,
            "execution {}: {} m from the target ({})",
            e.execution, e.error_m, e.failures
        );
        assert!(
            (e.final_pos[2] - 0.14).abs() < 0.01,
            "crate at z {}",
            e.final_pos[2]
        );
    }
}

#[test]
fn without_its_correction_round_the_reshaped_task_fails() {
    // The same trial with no correction allowed: its executions are the original policy's.
    let o = trial_with_rounds(&CrateSync, 1, 0);
    assert_eq!(o.trial.correction_rounds, 0);
    assert_replays(&o);
    assert!(o.trial.capped);
    assert!(o.executions.iter().all(|e| !e.success));
    let o = trial_with_rounds(&Handover, 1, 0);
    assert_eq!(o.trial.correction_rounds, 0);
    assert!(
        o.executions.iter().all(|e| !e.success),
        "{:?}",
        o.executions
    );
}

#[test]
fn the_handover_needs_its_hold_and_then_repeats_when_the_arms_are_dragged_back() {
    let o = one_trial(&Handover, 2);
    let t = &o.trial;
    eprintln!("{t:?}");
    assert_replays(&o);
    // The negative control: both arms start at once and the left one takes nothing from the
    // centre line; the box does not reach its place.
    assert!(!t.control_success);
    assert!(t.control_error_m > bimanual::SUCCESS_RADIUS_M);
    assert_eq!(t.round_kinds.split(';').next(), Some("hold_until_placed"));
    // Dragged back to the start, away from the demonstration: σ rises and the stiffness
    // falls (eq. 15), and the right arm's time belief jumps back to the start.
    let beta = t.drag_beta_min.unwrap();
    assert!(beta < 0.5, "stiffness only fell to β = {beta}");
    let jump = t.drag_belief_jump_s.unwrap();
    assert!(jump > 10.0, "the time belief moved back only {jump} s");
    // The reference (where the correction round left the box) is the task's place target.
    let model = Model::from_xml_str(&SceneParams::handover().to_mjcf()).unwrap();
    let mut data = simple_bimanual::mujoco::Data::new(&model).unwrap();
    data.forward().unwrap();
    let place = data.site_pos(model.site("box_place").unwrap());
    let off = ((t.reference[0] - place[0]).powi(2) + (t.reference[1] - place[1]).powi(2)).sqrt();
    assert!(off < 0.05, "the reference is {off} m from the place target");
    assert_eq!(o.executions.len(), 2);
    for e in &o.executions {
        eprintln!("{e:?}");
        // Put back by hand within ± 5 mm and ± 3° of where the box was taught, then
        // autonomous.
        assert!(
            (e.object_dx_m - t.object_dx_m).abs() <= 0.005
                && (e.object_dy_m - t.object_dy_m).abs() <= 0.005
                && e.object_yaw_deg.abs() <= 3.0
        );
        assert!(
            e.success,
            "execution {}: {} m from the target ({})",
            e.execution, e.error_m, e.failures
        );
    }
    // Each arm's taught path ends clear of its start: after it let go of the box for the last
    // time, it stays more than 2 λ_x = 0.1 m from its start and from the 15 cm above it, where
    // the teacher brings it down when dragging it back (else the time belief would stay at
    // the end: σ under its threshold, the belief one sample per step).
    let scene = SceneParams::handover();
    for (name, side) in [
        ("demo_left", simple_bimanual::robot::Side::Left),
        ("demo_right", simple_bimanual::robot::Side::Right),
    ] {
        let rec = &o.recordings.iter().find(|(n, _)| n == name).expect(name).1;
        let demo = rec.arm(side).expect("the taught arm");
        let base = scene.base_pos(side);
        let world = |p: &[f64; 3]| [p[0] + base[0], p[1] + base[1], p[2] + base[2]];
        let grip = demo.gripper.as_ref().expect("a gripper");
        let released = grip
            .iter()
            .rposition(|&w| w < simple_bimanual::execution::GRASP_BELOW_M)
            .expect("a grasp");
        let start = world(&demo.positions[0]);
        let clear = demo.positions[released..]
            .iter()
            .map(|p| {
                (0..=15)
                    .map(|k| {
                        let above = [start[0], start[1], start[2] + 0.01 * k as f64];
                        dist(&world(p), &above)
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        eprintln!("{name}: the end of the path passes {clear:.3} m from the start");
        assert!(
            clear > 0.1,
            "{name}: the end of the path passes {clear} m from the start"
        );
    }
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
    let (a, b) = (scratch("sync-j1"), scratch("sync-j2"));
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        let o = Command::new(bin)
            .args([
                "--trials",
                "2",
                "--executions",
                "1",
                "--jobs",
                jobs,
                "--video",
                "quick",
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
    // Trial 0's runs, each a folder `simple render` takes, and their video.
    for f in [
        "crate_sync.mp4",
        "crate_sync_video.png",
        "trial_0/runs/uncorrected/qpos.csv",
        "trial_0/runs/uncorrected/scene.xml",
        "trial_0/runs/execution_0/manifest.json",
    ] {
        assert!(fa.iter().any(|x| x.0 == f), "no {f}");
    }
    assert!(!fa.iter().any(|x| x.0.starts_with("trial_1/runs")));
    let summary =
        String::from_utf8_lossy(&fa.iter().find(|f| f.0 == "summary.csv").unwrap().1).into_owned();
    assert!(
        summary.starts_with(
            "experiment,trials,executions,successes,successes_ref,final_err_mean_m,\
             final_err_std_m,final_err_ref_mean_m,final_err_ref_std_m,paper_mean_m,paper_std_m,\
             correction_rounds_mean,correction_rounds_min,correction_rounds_max,capped_trials,\
             control_successes\ncrate_sync,2,2,"
        ),
        "{summary}"
    );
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
    // The teacher decides from what it sees at every step, not from the log: crate_sync's
    // person watches both plates and holds the early one (its trial is the shortest of the
    // three tasks with a correction, so the two runs cost the least here).
    let bin = env!("CARGO_BIN_EXE_crate_sync");
    let dirs = [scratch("rate10"), scratch("rate50")];
    for (dir, rate) in dirs.iter().zip(["10", "50"]) {
        let o = Command::new(bin)
            .args([
                "--trials",
                "1",
                "--executions",
                "1",
                "--log-rate",
                rate,
                "--video",
                "none",
                "--out",
            ])
            .arg(dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // The person corrected in this trial (a decision the log could have changed).
    let rounds = common::csv_column(&dirs[0].join("trials.csv"), "correction_rounds");
    assert!(rounds[0].parse::<u32>().unwrap() >= 1, "{rounds:?}");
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
