//! The gripper closes and opens at a bounded speed, as the Franka Hand does (the authors
//! command 0.1 m/s, SIMPLe `panda.py` at bcd86cb): measured on the hand-over scene's grippers,
//! commanded by the teacher's button.

mod common;

use simple_bimanual::execution::{Session, SessionParams, GRIPPER_SPEED};
use simple_bimanual::mujoco::Model;
use simple_bimanual::robot::Side;
use simple_bimanual::scene::SceneParams;
use simple_bimanual::teacher::{Action, ActionKind, HandParams, Teacher};

/// The right gripper closed at 0.5 s and opened at 2 s with `speed`: the fastest change of its
/// opening between two log rows (m/s), and its opening at 0.6 s, 1.9 s and 3 s (m).
fn close_and_open(speed: Option<f64>) -> (f64, [f64; 3]) {
    let model = Model::from_xml_str(&SceneParams::handover().to_mjcf()).unwrap();
    let button = |start_s: f64, end_s: f64, width: f64| Action {
        arm: 1,
        start_s,
        end_s,
        kind: ActionKind::Gripper { width },
    };
    let script = vec![
        button(0.0, 0.5, 0.08),
        button(0.5, 2.0, 0.0),
        button(2.0, 3.0, 0.08),
    ];
    let teacher = Teacher::new(
        HandParams::default(),
        script,
        &mut simple_bimanual::rng::Rng::for_unit(0, "gripper", 0),
    );
    let params = SessionParams {
        log_rate_hz: 100.0,
        gripper_speed_m_per_s: speed,
        ..SessionParams::default()
    };
    let mut s = Session::new(&model, &Side::BOTH, vec![None, None], teacher, params).unwrap();
    let result = s.run().unwrap();
    let rows: Vec<(f64, f64)> = result
        .log
        .iter()
        .filter(|r| r.arm == Side::Right)
        .map(|r| (r.t_s - result.start_time, r.gripper_m.unwrap()))
        .collect();
    let fastest = rows
        .windows(2)
        .map(|w| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0)).abs())
        .fold(0.0, f64::max);
    let at = |t: f64| rows.iter().rev().find(|r| r.0 <= t).unwrap().1;
    (fastest, [at(0.6), at(1.9), at(3.0)])
}

#[test]
fn the_gripper_moves_at_the_franka_hands_speed_and_the_servo_alone_is_faster() {
    let (bounded, w) = close_and_open(Some(GRIPPER_SPEED));
    eprintln!("bounded: fastest {bounded:.3} m/s, opening {w:?}");
    // 0.1 s after the button: at most 1 cm closed; closed by 1.9 s; open again at 3 s.
    assert!(
        bounded <= GRIPPER_SPEED * 1.1,
        "the fingers moved at {bounded} m/s"
    );
    assert!(
        w[0] > 0.08 - 0.012,
        "0.1 s after the button it is already at {} m",
        w[0]
    );
    assert!(w[1] < 0.005 && w[2] > 0.07, "{w:?}");
    let (servo, _) = close_and_open(None);
    eprintln!("servo alone: fastest {servo:.3} m/s");
    assert!(
        servo > 3.0 * GRIPPER_SPEED,
        "the servo alone moved at only {servo} m/s"
    );
}
