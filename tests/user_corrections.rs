//! The corrections study (paper §V-E, a proxy with simulated teachers): the offset defeats the
//! original policy (the negative control) and a strong teacher corrects it; the hand's work is
//! the work of physics for a constant push; a hand too weak for the robot's impedance cannot
//! correct as a strong one does; the statistics; the same bytes whatever `--jobs`.

mod common;

use common::scratch;

use std::path::Path;
use std::process::Command;

use nalgebra::Vector3;
use simple_bimanual::execution::{Flow, Session};
use simple_bimanual::experiment::user_studies::corrections::{
    self, correlation, task, CorrConfig, PairSetup,
};
use simple_bimanual::experiment::{bimanual, Plan};
use simple_bimanual::mujoco::Model;
use simple_bimanual::robot::Side;
use simple_bimanual::teacher::{Action, ActionKind, HandParams, Teacher};

fn config() -> CorrConfig {
    corrections::default_config(&Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 10.0,
    })
}

fn model(c: &CorrConfig) -> Model {
    bimanual::compile(c.scene_params()).expect("the scene compiles")
}

fn hand(force_max: f64) -> HandParams {
    HandParams {
        force_max,
        ..HandParams::default()
    }
}

#[test]
fn the_offset_defeats_the_original_policy_and_a_strong_teacher_corrects_it() {
    let mut c = config();
    c.teachers.force_max_n = [55.0, 55.0];
    c.teachers.grip_stiffness_n_per_m = [3000.0, 3000.0];
    let m = model(&c);
    let setup = PairSetup {
        model: &m,
        nominal: c.nominal_start(),
        teacher: 0,
        waypoints: 0,
    };
    let o = corrections::run_pair(&setup, &c).expect("the pair runs");
    let radius = c.protocol.success_radius_m;
    // The control: the original policy, the box 10 cm nearer the robot, ends off the crate's
    // centre by more than the success radius.
    assert!(!o.control_success, "{o:?}");
    assert!(o.control_error_m > radius, "{}", o.control_error_m);
    let [corr, redo] = [&o.methods[0], &o.methods[1]];
    assert!(
        corr.rounds >= 1 && corr.accepted && !corr.capped,
        "{corr:?}"
    );
    assert!(corr.executions[0].1 < radius && corr.executions[0].1 < o.control_error_m);
    assert!(redo.rounds >= 1 && redo.accepted, "{redo:?}");
    // With this teacher the default direction: correcting holds the plates for less time and
    // does less work than demonstrating again (the two tests below turn it round); but from
    // the first touch to the task's end a correction lasts the execution it corrects, and the
    // person spends no less time on the task than re-demonstrating (within 20 %).
    assert!(
        corr.effort.engaged_s < redo.effort.engaged_s,
        "{corr:?} {redo:?}"
    );
    assert!(corr.effort.work_j < redo.effort.work_j);
    assert!(
        corr.span_s > 0.8 * redo.span_s,
        "{} vs {}",
        corr.span_s,
        redo.span_s
    );
    // Both methods had the hands on the arms, within the hand's force limit.
    for m in &o.methods {
        let e = &m.effort;
        assert!(
            e.engaged_s > 0.5 && e.work_j > 0.0 && e.path_m > 0.05,
            "{m:?}"
        );
        assert!(e.peak_force_n <= 55.0 + 1e-6, "{m:?}");
    }
}

#[test]
fn the_hands_work_is_force_times_displacement_for_a_constant_push() {
    // A constant 20 N push along +x on the left plate of an arm holding still (600 N/m):
    // the plate moves monotonically towards its new equilibrium (F / K = 3.3 cm), so
    // ∫|F·v| dt = F·Δx over the push, its force–time integral is |F|·T, and the hand is
    // engaged for T.
    let c = config();
    let m = model(&c);
    let (f, push_s) = (Vector3::new(20.0, 0.0, 0.0), 1.5);
    let mut teacher = Teacher::idle();
    teacher.push(Action {
        arm: 0,
        start_s: 0.0,
        end_s: push_s,
        kind: ActionKind::Press {
            force: f,
            ramp_s: 1e-9,
        },
    });
    let mut s =
        Session::new(&m, &Side::BOTH, vec![None, None], teacher, c.session()).expect("a session");
    let (mut x0, mut x1) = (None, None);
    let r = s
        .run_with(|obs, _, _| {
            // The state the step's force was computed from: at t − dt.
            let p = obs.hands[0].pos;
            if x0.is_none() {
                x0 = Some(p);
            }
            if obs.t_s <= push_s + 1e-9 {
                x1 = Some(p);
            }
            if obs.t_s >= push_s + 0.5 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        })
        .expect("it runs");
    let (x0, x1) = (x0.expect("observed"), x1.expect("observed"));
    let expected = f.dot(&(x1 - x0));
    let e = r.effort[0];
    assert!(
        expected > 0.02 * 20.0 * 0.5,
        "the plate moved {:?}",
        x1 - x0
    );
    assert!(
        (e.work_j - expected).abs() < 0.03 * expected,
        "work {} J, F·Δx {expected} J",
        e.work_j
    );
    assert!((e.impulse_ns - 20.0 * push_s).abs() < 20.0 * 0.002);
    assert!((e.engaged_s - push_s).abs() < 0.002);
    assert!((e.peak_force_n - 20.0).abs() < 1e-9);
    // The other arm was not touched.
    assert_eq!(r.effort[1].work_j, 0.0);
    assert_eq!(r.effort[1].engaged_s, 0.0);
}

#[test]
fn a_hand_weaker_than_the_robots_impedance_cannot_correct_as_a_strong_one_does() {
    // The same demonstration (a 50 N hand), corrected at the new start by a 55 N hand and by
    // an 8 N one. Near its demonstration the arm holds with 600 N/m (β ≈ 1): an 8 N hand moves
    // a plate at most 8 / 600 ≈ 1.3 cm there, against the 10 cm the box moved, so it cannot
    // steer the plates onto the box in one round; it either needs more rounds or fails.
    let mut c = config();
    c.protocol.max_rounds = 3;
    let m = model(&c);
    let setup = PairSetup {
        model: &m,
        nominal: c.nominal_start(),
        teacher: 0,
        waypoints: 0,
    };
    let mut safety = task::Safety::default();
    let (original, _) =
        task::first_demonstration(&setup, &c, hand(50.0), &mut safety).expect("demo");
    let strong = task::correct(&setup, &c, &original, hand(55.0), &mut safety).expect("strong");
    let weak = task::correct(&setup, &c, &original, hand(8.0), &mut safety).expect("weak");
    let (s, w) = (&strong.outcome, &weak.outcome);
    assert!(s.accepted && s.rounds == 1, "{s:?}");
    assert!(!w.accepted || w.rounds > s.rounds, "{w:?}");
    // The weak hand pushed at its limit.
    assert!((w.effort.peak_force_n - 8.0).abs() < 1e-6, "{w:?}");
}

#[test]
fn the_correlation_tests_match_the_student_t_distribution() {
    // x = 1..5, y a swap of neighbours: Σdx·dy = 8, Σdx² = Σdy² = 10, so r = 0.8 and
    // t = r √(3 / (1 − r²)) = 2.309 with 3 degrees of freedom: just under t(0.95, 3) = 2.353,
    // so the two-sided p is just above 0.10.
    let c = correlation(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 1.0, 4.0, 3.0, 5.0]);
    assert!((c.pearson - 0.8).abs() < 1e-12);
    assert!(
        (c.spearman - 0.8).abs() < 1e-12,
        "the values are their ranks"
    );
    assert!(c.pearson_p > 0.10 && c.pearson_p < 0.11, "{}", c.pearson_p);
    assert!(c.pearson_ci.0 < 0.8 && 0.8 < c.pearson_ci.1);
    // A monotone but curved relation: Spearman's ρ is 1, Pearson's r is not.
    let x: Vec<f64> = (1..=8).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|v| v.powi(4)).collect();
    let c = correlation(&x, &y);
    assert!((c.spearman - 1.0).abs() < 1e-12 && c.spearman_p == 0.0);
    assert!(c.pearson < 0.99 && c.pearson > 0.8);
}

/// Teacher 0's pair without waypoints, with the configuration changed by `f`.
fn pair_with(f: impl FnOnce(&mut CorrConfig)) -> corrections::PairOutcome {
    let mut c = config();
    f(&mut c);
    let m = model(&c);
    let setup = PairSetup {
        model: &m,
        nominal: c.nominal_start(),
        teacher: 0,
        waypoints: 0,
    };
    corrections::run_pair(&setup, &c).expect("the pair runs")
}

#[test]
fn a_fast_demonstrator_spends_less_time_hands_on_demonstrating_again_than_correcting() {
    // Correcting saves hands-on time when a demonstration takes longer than steering the
    // plates until the box is up: a person who demonstrates 2.5 times as fast (the whole task
    // in about 4 s) re-demonstrates in less time than a correction round holds the plates,
    // so the comparison can come out the other way.
    let o = pair_with(|c| c.teachers.speed_factor = [2.5, 2.5]);
    let [corr, redo] = [&o.methods[0], &o.methods[1]];
    assert!(
        redo.effort.engaged_s < corr.effort.engaged_s,
        "re-demonstrating {:.1} s, correcting {:.1} s",
        redo.effort.engaged_s,
        corr.effort.engaged_s
    );
    // (Their time on the task is not bounded below by the hands-on time: it ends at the plates'
    // last motion, and a person may keep hold of still plates after it.)
    assert!(corr.span_s > 0.0 && redo.span_s > 0.0);
}

#[test]
fn a_teacher_who_keeps_holding_on_pays_more_correcting_than_demonstrating_again() {
    // A person who does not let go once the plates carry the box, but keeps steering while the
    // robot carries it to the crate, holds against an arm that moves on its own: work,
    // force-time and hands-on time of correcting then exceed those of a new demonstration
    // (the paper's users found corrections more physically tiring, Q4). One round suffices.
    let o = pair_with(|c| {
        c.task.let_go_lift_m = 1.0;
        c.protocol.max_rounds = 1;
    });
    let [corr, redo] = [&o.methods[0], &o.methods[1]];
    let (c, r) = (&corr.effort, &redo.effort);
    assert!(
        c.impulse_ns > r.impulse_ns,
        "force-time {} vs {}",
        c.impulse_ns,
        r.impulse_ns
    );
    assert!(c.work_j > r.work_j, "work {} vs {}", c.work_j, r.work_j);
    assert!(
        c.engaged_s > r.engaged_s,
        "hands on {} vs {}",
        c.engaged_s,
        r.engaged_s
    );
}

fn run(out: &Path, jobs: &str) {
    let status = Command::new(env!("CARGO_BIN_EXE_simple"))
        .args([
            "run",
            "user_corrections",
            "--quick",
            "--jobs",
            jobs,
            "--out",
        ])
        .arg(out)
        .status()
        .expect("simple runs");
    assert!(status.success());
}

#[test]
fn the_same_seed_writes_the_same_bytes_with_one_or_two_jobs() {
    let (a, b) = (scratch("jobs1"), scratch("jobs2"));
    run(&a, "1");
    run(&b, "2");
    for f in [
        "methods.csv",
        "strength.csv",
        "tests.csv",
        "user_corrections.svg",
        "user_corrections.png",
    ] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert_eq!(x.expect("written"), y.expect("written"), "{f}");
    }
    // The tables are tidy: no NaN (an undefined value is an empty cell), and every number has
    // a fixed count of decimals (at most 8: no unrounded floats).
    for f in ["methods.csv", "strength.csv", "tests.csv"] {
        let text = std::fs::read_to_string(a.join(f)).expect("written");
        assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "{f}: {text}"
        );
        for cell in text.lines().skip(1).flat_map(|l| l.split(',')) {
            if let Some((_, decimals)) = cell.split_once('.') {
                if cell.parse::<f64>().is_ok() {
                    assert!(decimals.len() <= 8, "{f}: {cell}");
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}
