//! Algorithm 1 in co-simulation: executing the authors' real recordings, and the teacher
//! holding, dragging and correcting an arm (Algorithm 1 of the paper).

mod common;

use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use simple_bimanual::execution::{Clock, Session, SessionParams, SessionResult};
use simple_bimanual::mujoco::Model;
use simple_bimanual::policy::{ArmDemo, Recording};
use simple_bimanual::policy::{BeliefUpdate, GgpParams};
use simple_bimanual::rng::Rng;
use simple_bimanual::robot::Side;
use simple_bimanual::teacher::{Action, ActionKind, HandParams, Teacher};

fn recordings_dir() -> PathBuf {
    common::recordings_dir()
}

fn model() -> Model {
    Model::from_xml_file(common::repo_path("models/dual_panda.xml")).unwrap()
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Mean over the executed samples of the distance to the nearest demonstrated sample, m.
fn mean_path_error(executed: &ArmDemo, demo: &ArmDemo) -> f64 {
    executed
        .positions
        .iter()
        .map(|p| {
            demo.positions
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / executed.len() as f64
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn run(model: &Model, demos: Vec<Option<ArmDemo>>, teacher: Teacher) -> SessionResult {
    let mut s = Session::new(model, &Side::BOTH, demos, teacher, SessionParams::default()).unwrap();
    s.run().unwrap()
}

#[test]
fn real_recordings_are_executed_within_2_cm_of_their_paths() {
    let dir = recordings_dir();
    let model = model();
    for (file, single) in [
        ("dual_last", Side::Right),
        ("panda_left_last", Side::Left),
        ("panda_right_last", Side::Right),
    ] {
        let rec = Recording::read(&dir.join(format!("{file}.npz")), 30.0, single).unwrap();
        let demos: Vec<Option<ArmDemo>> = Side::BOTH.iter().map(|s| rec.arm(*s).cloned()).collect();
        let result = run(&model, demos.clone(), Teacher::idle());
        for (i, side) in Side::BOTH.iter().enumerate() {
            let Some(demo) = &demos[i] else { continue };
            let exec = result.recording.arm(*side).unwrap();
            assert!(result.finished[i], "{file} {side:?} did not finish");
            let mean = mean_path_error(exec, demo);
            let end = dist(
                exec.positions.last().unwrap(),
                demo.positions.last().unwrap(),
            );
            let q_exec = quat(*exec.orientations.as_ref().unwrap().last().unwrap());
            let q_demo = quat(*demo.orientations.as_ref().unwrap().last().unwrap());
            let angle = q_exec.angle_to(&q_demo);
            eprintln!(
                "{file} {side:?}: mean {mean:.4} m, end {end:.4} m, orientation {angle:.4} rad"
            );
            assert!(mean < 0.02, "{file} {side:?}: mean path error {mean} m");
            assert!(end < 0.02, "{file} {side:?}: end error {end} m");
            assert!(
                angle < 0.1,
                "{file} {side:?}: final orientation error {angle} rad"
            );
        }
    }
}

fn right_demo() -> ArmDemo {
    let rec = Recording::read(
        &recordings_dir().join("panda_right_last.npz"),
        30.0,
        Side::Right,
    )
    .unwrap();
    rec.arm(Side::Right).unwrap().clone()
}

fn teacher(script: Vec<Action>) -> Teacher {
    Teacher::new(
        HandParams::default(),
        script,
        &mut Rng::for_unit(3, "teacher", 0),
    )
}

const RIGHT: usize = 1;

/// How far arm RIGHT's time belief advances while the teacher holds it for 3 s (from 0.3 s
/// into the hold, when the hand has stopped the arm, to its end), and whether it finished.
fn held_belief_advance(update: BeliefUpdate) -> (f64, bool) {
    let model = model();
    let demo = right_demo();
    let hold = Action {
        arm: RIGHT,
        start_s: 6.0,
        end_s: 9.0,
        kind: ActionKind::Hold,
    };
    let mut params = SessionParams::default();
    params.ggp.belief_update = update;
    let mut s = Session::new(
        &model,
        &Side::BOTH,
        vec![None, Some(demo)],
        teacher(vec![hold]),
        params,
    )
    .unwrap();
    let result = s.run().unwrap();
    let tb = &result.time_beliefs[RIGHT];
    let at = |t: f64| {
        tb.iter()
            .rev()
            .find(|(s, _)| *s <= t)
            .map(|(_, b)| *b)
            .unwrap()
    };
    (at(9.0) - at(6.3), result.finished[RIGHT])
}

#[test]
fn a_held_arm_waits_and_then_continues_with_either_belief_update() {
    // The paper's rule (t_b ← time of the selected goal, λ_t = 0.05 s, our time-cost cap 2)
    // and the authors' (one sample per step while σ is below its threshold): held still, the
    // arm's pose matches the node where it was stopped better than any later node, so the
    // belief "virtually stops" (paper §V-A).
    for update in [BeliefUpdate::GoalTime, BeliefUpdate::OneSample] {
        let (advance, finished) = held_belief_advance(update);
        eprintln!("{update:?}: time belief advanced {advance:.3} s during the 3 s hold");
        assert!(
            advance < 0.3,
            "{update:?}: the time belief advanced {advance} s while held"
        );
        assert!(
            finished,
            "{update:?}: the arm did not finish after the hold"
        );
    }
}

/// What arm RIGHT does while the teacher holds it on its path for 3 s (from 0.5 s into the
/// hold, when the hand has stopped it, to its end) with the GGP `ggp`: the smallest β, the
/// mean force the hand feels (the arm's pull along its path, N) and whether it finished.
fn held_arm(ggp: GgpParams) -> (f64, f64, bool) {
    let model = model();
    let hold = Action {
        arm: RIGHT,
        start_s: 6.0,
        end_s: 9.0,
        kind: ActionKind::Hold,
    };
    let params = SessionParams {
        ggp,
        ..SessionParams::default()
    };
    let mut s = Session::new(
        &model,
        &Side::BOTH,
        vec![None, Some(right_demo())],
        teacher(vec![hold]),
        params,
    )
    .unwrap();
    let result = s.run().unwrap();
    let during = |t: f64| (6.5..9.0).contains(&t);
    let beta = result.betas[RIGHT]
        .iter()
        .filter(|(t, _)| during(*t))
        .map(|(_, b)| *b)
        .fold(1.0, f64::min);
    let pulls: Vec<f64> = result
        .log
        .iter()
        .filter(|r| r.arm == Side::Right && during(r.t_s - result.start_time))
        .map(|r| r.f_ext_n)
        .collect();
    let pull = pulls.iter().sum::<f64>() / pulls.len() as f64;
    (beta, pull, result.finished[RIGHT])
}

#[test]
fn a_held_arm_on_its_path_stays_stiff_and_pulls_along_it_with_the_authors_ggp() {
    // The authors' code (SIMPLe at bcd86cb): the time term clipped at 1 and σ_th = 1 − e⁻²,
    // so a node within λ_x of the held hand always has k ≥ e⁻² and β stays 1; the belief runs
    // ahead one sample per step until the attractor, 3 samples after it, is about λ_x ahead:
    // the arm pulls along its path with up to the saturated 600 N/m × 0.05 m = 30 N, the pull
    // the paper's person holds back. A held arm that goes soft (β < 1, as with the paper's
    // text below) fails this test.
    let (beta, pull, finished) = held_arm(GgpParams::authors_code());
    eprintln!("authors_code: held 3 s, β ≥ {beta:.3}, mean pull {pull:.1} N");
    // The paper's text (σ_th = 1 − e⁻¹, time cost capped at 2, the goal's time as belief),
    // measured beside it for the report.
    let (beta_p, pull_p, _) = held_arm(GgpParams::paper_text());
    eprintln!("paper_text: held 3 s, β ≥ {beta_p:.3}, mean pull {pull_p:.1} N");
    assert!(beta > 0.99, "the held arm went soft: β = {beta}");
    assert!(
        (5.0..=35.0).contains(&pull),
        "the held arm pulls {pull} N (expected a steady pull, at most the 30 N saturation)"
    );
    assert!(finished, "the arm did not finish after the hold");
}

#[test]
fn with_a_shared_clock_holding_one_arm_stops_both() {
    // The authors' `execute_dual`: one time index for both arms, advancing only while both are
    // within 8 cm of their recorded poses there. Hold the left arm 3 s: the index (so the
    // right arm too) stops once the left arm's next pose is 8 cm away; each arm's own GGP
    // (the per-arm clock) lets the right arm go on.
    let model = model();
    let rec = Recording::read(&recordings_dir().join("dual_last.npz"), 30.0, Side::Right).unwrap();
    let demos: Vec<Option<ArmDemo>> = Side::BOTH.iter().map(|s| rec.arm(*s).cloned()).collect();
    // 1.5–4.5 s: the left arm of this recording moves 0.4 m (towards the crate and down).
    let hold = Action {
        arm: 0,
        start_s: 1.5,
        end_s: 4.5,
        kind: ActionKind::Hold,
    };
    let advance = |clock: Clock| {
        let params = SessionParams {
            clock,
            ..SessionParams::default()
        };
        let mut s = Session::new(
            &model,
            &Side::BOTH,
            demos.clone(),
            teacher(vec![hold.clone()]),
            params,
        )
        .unwrap();
        let result = s.run().unwrap();
        let at = |arm: usize, t: f64| {
            result.time_beliefs[arm]
                .iter()
                .rev()
                .find(|(s, _)| *s <= t)
                .map(|(_, b)| *b)
                .unwrap()
        };
        let same = result.time_beliefs[0]
            .iter()
            .zip(&result.time_beliefs[1])
            .all(|(l, r)| l.1 == r.1);
        (
            at(RIGHT, 4.5) - at(RIGHT, 1.5),
            same,
            result.finished.clone(),
        )
    };
    let (shared, same, finished) = advance(Clock::Shared { within_m: 0.08 });
    let (own, _, _) = advance(Clock::PerArm);
    eprintln!("right arm's time during the left's 3 s hold: shared {shared:.3} s, own {own:.3} s");
    assert!(
        same,
        "the two arms' time beliefs differ under a shared clock"
    );
    assert!(
        shared < 1.5,
        "the shared index went on {shared} s while the left arm was held"
    );
    assert!(
        own > shared + 1.0,
        "the right arm's own GGP advanced only {own} s"
    );
    assert_eq!(
        finished,
        vec![true, true],
        "not both finished after the hold"
    );
}

#[test]
fn dragging_away_lowers_the_stiffness_and_the_arm_rejoins_after_release() {
    let model = model();
    let demo = right_demo();
    // Drag 20 cm sideways (towards the other arm), where the path never goes, and hold there;
    // then let go.
    let s = Session::new(
        &model,
        &Side::BOTH,
        vec![None, Some(demo.clone())],
        Teacher::idle(),
        SessionParams::default(),
    )
    .unwrap();
    let base = s.plant().data.body_pos(s.plant().arms()[RIGHT].base);
    drop(s);
    let mid = demo.positions[demo.len() / 3];
    let to = Vector3::new(base[0] + mid[0], base[1] + mid[1] - 0.2, base[2] + mid[2]);
    let nearest_on_path = demo
        .positions
        .iter()
        .map(|p| dist(p, &[mid[0], mid[1] - 0.2, mid[2]]))
        .fold(f64::INFINITY, f64::min);
    assert!(
        nearest_on_path > 0.15,
        "the drag target is {nearest_on_path} m from the path"
    );
    let drag = Action {
        arm: RIGHT,
        start_s: 5.0,
        end_s: 9.0,
        kind: ActionKind::DragTo {
            to,
            via: Vec::new(),
            travel_s: 2.0,
        },
    };
    // With either reading of σ (the authors' code, and the paper's text): dragged 20 cm from
    // its path the arm goes soft (eq. 15), held stiff on it (the test above) it does not.
    for (name, ggp) in [
        ("paper_text", GgpParams::paper_text()),
        ("authors_code", GgpParams::authors_code()),
    ] {
        let params = SessionParams {
            ggp,
            ..SessionParams::default()
        };
        let mut s = Session::new(
            &model,
            &Side::BOTH,
            vec![None, Some(demo.clone())],
            teacher(vec![drag.clone()]),
            params,
        )
        .unwrap();
        let result = s.run().unwrap();
        let min_beta = result.betas[RIGHT]
            .iter()
            .filter(|(t, _)| *t > 5.0 && *t < 9.0)
            .map(|(_, b)| *b)
            .fold(1.0, f64::min);
        eprintln!("{name}: smallest stiffness fraction while dragged: {min_beta:.3}");
        assert!(
            min_beta < 0.5,
            "{name}: stiffness stayed at {min_beta} of nominal"
        );
        assert!(
            result.finished[RIGHT],
            "{name}: the arm did not rejoin and finish"
        );
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("simple-exec-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_local_correction_is_followed_and_the_rest_of_the_path_kept() {
    let model = model();
    let demo = right_demo();
    // Push sideways (world y) between 6 s and 10 s of the execution.
    let push = Action {
        arm: RIGHT,
        start_s: 6.0,
        end_s: 10.0,
        // A person's push of 18 N: about 3 cm against the arm's 600 N/m (a stronger
        // constant push runs away once σ lowers the stiffness, eq. 15).
        kind: ActionKind::Press {
            force: Vector3::new(0.0, 18.0, 0.0),
            ramp_s: 0.8,
        },
    };
    let corrected = run(&model, vec![None, Some(demo.clone())], teacher(vec![push]));
    let new_demo = corrected.recording.arm(Side::Right).unwrap().clone();
    // The correction really moved the path: the largest deviation from the original is cm-sized.
    let shift = new_demo
        .positions
        .iter()
        .map(|p| {
            demo.positions
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    eprintln!("largest deviation of the corrected demonstration: {shift:.4} m");
    assert!(shift > 0.03, "the push moved the path only {shift} m");
    // Execute the new demonstration without the teacher.
    let again = run(&model, vec![None, Some(new_demo.clone())], Teacher::idle());
    let exec = again.recording.arm(Side::Right).unwrap();
    // Split the new demonstration into its corrected segment (farther than 2 cm from the
    // original) and the rest, and measure the execution against each.
    let corrected_seg: Vec<[f64; 3]> = new_demo
        .positions
        .iter()
        .copied()
        .filter(|p| {
            demo.positions
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
                > 0.02
        })
        .collect();
    assert!(corrected_seg.len() > 10);
    let near_corrected = exec
        .positions
        .iter()
        .filter(|p| {
            corrected_seg
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
                < 0.03
        })
        .map(|p| {
            new_demo
                .positions
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .collect::<Vec<_>>();
    let mean_corrected = near_corrected.iter().sum::<f64>() / near_corrected.len() as f64;
    eprintln!(
        "execution vs corrected segment: {mean_corrected:.4} m over {} samples",
        near_corrected.len()
    );
    assert!(
        mean_corrected < 0.01,
        "the execution strays {mean_corrected} m from the corrected segment"
    );
    let elsewhere: Vec<f64> = exec
        .positions
        .iter()
        .filter(|p| {
            corrected_seg
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
                > 0.05
        })
        .map(|p| {
            demo.positions
                .iter()
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let mean_elsewhere = elsewhere.iter().sum::<f64>() / elsewhere.len() as f64;
    eprintln!(
        "execution vs original elsewhere: {mean_elsewhere:.4} m over {} samples",
        elsewhere.len()
    );
    assert!(
        mean_elsewhere < 0.015,
        "away from the correction it strays {mean_elsewhere} m"
    );
    assert!(again.finished[RIGHT]);
}

#[test]
fn npz_csv_npz_round_trip_keeps_every_value() {
    let dir = temp_dir("npz");
    let mut written = Vec::new();
    for (file, single) in [("dual_last", Side::Right), ("panda_left_last", Side::Left)] {
        let rec =
            Recording::read(&recordings_dir().join(format!("{file}.npz")), 30.0, single).unwrap();
        let csv = dir.join(format!("{file}.csv"));
        rec.write_csv(&csv).unwrap();
        let from_csv = Recording::read(&csv, 30.0, single).unwrap();
        assert_eq!(from_csv, rec, "{file}: CSV changed a value");
        let npz = dir.join(format!("{file}.npz"));
        from_csv.write_npz(&npz).unwrap();
        let back = Recording::read(&npz, 30.0, single).unwrap();
        assert_eq!(back, rec, "{file}: .npz → CSV → .npz changed a value");
        written.push((file, back, npz));
    }
    // The same recording gives the same bytes (no entry dated by the clock): written again
    // over 2 s later (a zip entry's time has a resolution of 2 s).
    std::thread::sleep(std::time::Duration::from_millis(2100));
    for (file, rec, npz) in written {
        let again = dir.join(format!("{file}-again.npz"));
        rec.write_npz(&again).unwrap();
        assert_eq!(
            std::fs::read(&again).unwrap(),
            std::fs::read(&npz).unwrap(),
            "{file}: the same recording written twice gave different .npz bytes"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn teach_save_load_execute_is_bit_identical() {
    let model = model();
    let dir = temp_dir("teach");
    // Teach the right arm along three waypoints (world frame) in teaching mode.
    let s = Session::new(
        &model,
        &Side::BOTH,
        vec![None, None],
        Teacher::idle(),
        SessionParams::default(),
    )
    .unwrap();
    let start = s.plant().states()[RIGHT].pos;
    drop(s);
    let waypoints = [
        Vector3::new(0.1, 0.0, -0.1),
        Vector3::new(0.2, -0.1, -0.15),
        Vector3::new(0.15, -0.15, -0.05),
    ]
    .iter()
    .map(|d| simple_bimanual::teacher::Waypoint {
        pos: start + d,
        rot: None,
    })
    .collect();
    let demo_action = Action {
        arm: RIGHT,
        start_s: 0.5,
        end_s: 6.0,
        kind: ActionKind::Demonstrate { waypoints },
    };
    let taught = run(&model, vec![None, None], teacher(vec![demo_action]));
    let demo = taught.recording.arm(Side::Right).unwrap().clone();
    // The arm really moved with the hand.
    let travelled = dist(
        demo.positions.first().unwrap(),
        demo.positions.last().unwrap(),
    );
    assert!(travelled > 0.1, "teaching moved the arm {travelled} m");
    let path = dir.join("demo.csv");
    Recording {
        arms: vec![(Side::Right, demo.clone())],
    }
    .write_csv(&path)
    .unwrap();
    let loaded = Recording::read(&path, 30.0, Side::Right)
        .unwrap()
        .arm(Side::Right)
        .unwrap()
        .clone();
    assert_eq!(loaded, demo);
    let a = run(&model, vec![None, Some(demo)], Teacher::idle());
    let b = run(&model, vec![None, Some(loaded)], Teacher::idle());
    assert!(
        a.log == b.log,
        "executions of the saved and loaded demonstration differ"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn recording_files_with_problems_are_rejected_with_the_reason() {
    let dir = temp_dir("bad");
    let cases = common::bad_recording_files();
    for (name, text, needle) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let err = Recording::read(&p, 30.0, Side::Right)
            .unwrap_err()
            .to_string();
        assert!(err.contains(needle), "{name}: {err}");
    }
    assert!(Recording::read(Path::new("/nonexistent.npz"), 30.0, Side::Right).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}
