//! The teacher's hand: bounded forces, holds, presses and lifts (unit tests).

use super::*;

#[test]
fn min_jerk_starts_and_ends_at_rest() {
    assert_eq!(min_jerk(0.0), 0.0);
    assert_eq!(min_jerk(1.0), 1.0);
    assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
    let h = 1e-6;
    assert!((min_jerk(h) - min_jerk(0.0)) / h < 1e-6);
    assert!((min_jerk(1.0) - min_jerk(1.0 - h)) / h < 1e-6);
}

fn seen(t: f64) -> Observation {
    Observation {
        t_s: t,
        ..Observation::for_arms(2)
    }
}

#[test]
fn hand_force_is_bounded_by_what_a_person_applies() {
    let mut rng = Rng::for_unit(0, "t", 0);
    let script = vec![Action {
        arm: 0,
        start_s: 0.0,
        end_s: 10.0,
        kind: ActionKind::DragTo {
            to: Vector3::new(1.0, 0.0, 0.0),
            via: Vec::new(),
            travel_s: 0.1,
        },
    }];
    let mut t = Teacher::new(HandParams::default(), script, &mut rng);
    let _ = t.wrench(0, &seen(0.0));
    let (f, _) = t.wrench(0, &seen(5.0));
    assert!((f.norm() - 50.0).abs() < 1e-9);
    assert!(f.x > 49.9);
    assert_eq!(t.wrench(1, &seen(5.0)).0, Vector3::zeros());
}

#[test]
fn a_released_hold_stops_pulling_and_keep_above_only_lifts() {
    let mut t = Teacher::idle();
    t.push(Action {
        arm: 0,
        start_s: 0.0,
        end_s: 10.0,
        kind: ActionKind::Hold,
    });
    let _ = t.wrench(0, &seen(0.0));
    let mut moved = seen(1.0);
    moved.hands[0].pos.x = 0.01;
    assert!(t.wrench(0, &moved).0.x < -29.0);
    t.release(0, 2.0);
    moved.t_s = 2.5;
    assert_eq!(t.wrench(0, &moved).0, Vector3::zeros());
    assert!(!t.touching(0, 2.5));
    let mut t = Teacher::idle();
    t.push(Action {
        arm: 1,
        start_s: 0.0,
        end_s: 10.0,
        kind: ActionKind::KeepAbove {
            z: 0.3,
            ramp_s: 0.1,
        },
    });
    let mut low = seen(5.0);
    low.hands[1].pos.z = 0.25;
    let f = t.wrench(1, &low).0;
    assert!(f.z > 0.0 && f.x == 0.0 && f.y == 0.0);
    low.hands[1].pos.z = 0.35;
    assert_eq!(t.wrench(1, &low).0, Vector3::zeros());
}
