//! The §V-D user-study proxy (simulated operators, not people): teleoperation as an input
//! (rate bounds, attention, the robot's safety reflex) and the study's t-test and determinism.

mod common;

use common::scratch;

use std::process::Command;

use nalgebra::{UnitQuaternion, Vector3};

use simple_bimanual::execution::input::{InputLimits, RateDevice, MICE};
use simple_bimanual::execution::{Flow, Session, SessionParams};
use simple_bimanual::experiment::bimanual::compile;
use simple_bimanual::experiment::bimanual::crate_async::{crate_center, crate_home};
use simple_bimanual::experiment::config;
use simple_bimanual::experiment::user_studies::teleop::{self, paired_t_test, task, Method};
use simple_bimanual::experiment::Plan;
use simple_bimanual::mujoco::Model;
use simple_bimanual::rng::Rng;
use simple_bimanual::robot::Side;
use simple_bimanual::teacher::operator::{Attention, Operator, Rate, SubGoal};
use simple_bimanual::teacher::person::Person;
use simple_bimanual::teacher::{HandView, Reflex, Teacher};

/// The study's scene, session parameters and configuration.
fn setup() -> (Model, SessionParams, teleop::UserTeleopConfig) {
    setup_with(|_| {})
}

/// [`setup`] with the configuration changed by `f` before the scene is compiled.
fn setup_with(
    f: impl FnOnce(&mut teleop::UserTeleopConfig),
) -> (Model, SessionParams, teleop::UserTeleopConfig) {
    let plan = Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 50.0,
    };
    let mut cfg = teleop::default_config(&plan);
    f(&mut cfg);
    let model = compile(cfg.scene.scene()).unwrap();
    let params = config::session_params(
        &cfg.policy,
        &cfg.controller,
        &cfg.execution,
        50.0,
        Some("crate"),
    );
    (model, params, cfg)
}

/// One attempt by `person` with `method` in the scene of `setup`, the box at its nominal spot,
/// the task's own plans (or `plans`).
fn attempt_in(
    (model, params, cfg): &(Model, SessionParams, teleop::UserTeleopConfig),
    person: Person,
    method: Method,
    plans: Option<[Vec<SubGoal>; 2]>,
) -> task::Taught {
    let c = crate_center(model).unwrap();
    let criteria = task::criteria(&cfg.scene, 0.05, 10f64.to_radians(), 0.02);
    let plans =
        plans.unwrap_or_else(|| Side::BOTH.map(|s| task::plan(s, c, &cfg.scene, &cfg.plan)));
    let input = cfg.interfaces.input(method, &cfg.teacher);
    let sense = cfg.interfaces.sense(method, &input);
    let op = Operator::new(person, plans, sense, Rng::for_unit(0, "test-person", 0));
    task::attempt(
        model,
        params,
        (op, input, cfg.teacher),
        (c, criteria),
        120.0,
        0.05,
    )
    .unwrap()
}

/// One attempt by `person` with `method` in the default scene.
fn attempt(person: Person, method: Method) -> task::Taught {
    attempt_in(&setup(), person, method, None)
}

/// A person with human delays: 0.25 s to see, 0.15 s/bit to choose, a 0.12 s/bit hand.
fn typical() -> Person {
    Person {
        reaction_s: 0.25,
        choice_s_per_bit: 0.15,
        fitts_b_s_per_bit: 0.12,
        ..Person::default()
    }
}

#[test]
fn attending_to_both_arms_succeeds_and_one_at_a_time_is_slower_or_fails() {
    let both = attempt(Person::default(), Method::Teleoperation);
    assert_eq!(both.failure, None, "{:?}", both.verdict);
    let one = attempt(
        Person {
            attention: Attention::OneAtATime,
            ..Person::default()
        },
        Method::Teleoperation,
    );
    assert!(
        one.failure.is_some() || one.duration_s > both.duration_s * 1.3,
        "one at a time: {:.1} s, {:?}; both: {:.1} s",
        one.duration_s,
        one.failure,
        both.duration_s
    );
    // The recorded demonstration moves no faster than the mice allow: the hand follows an
    // attractor that moves at most at the bound (some lag and spring overshoot: 25 %, plus
    // 1 cm/s of the recording's differencing at 30 Hz).
    let bound = MICE.speed_max_m_per_s;
    for (side, d) in &both.recording.arms {
        let fastest = d
            .positions
            .windows(2)
            .zip(d.times.windows(2))
            .map(|(p, t)| {
                let dp: f64 = (0..3)
                    .map(|k| (p[1][k] - p[0][k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                dp / (t[1] - t[0])
            })
            .fold(0.0, f64::max);
        assert!(
            fastest <= bound * 1.25 + 0.01,
            "{side}: {fastest:.3} m/s against a {bound} m/s bound"
        );
        assert!(
            fastest > 0.5 * bound,
            "{side} barely moved: {fastest:.3} m/s"
        );
    }
}

#[test]
fn an_input_never_moves_faster_than_its_limits_whatever_the_person_commands() {
    let limits = InputLimits {
        speed_max_m_per_s: 0.07,
        rate_max_rad_per_s: 0.3,
        leash_m: 10.0,
        leash_rad: 3.0,
    };
    let hands = vec![HandView::default(); 2];
    let mut d = RateDevice::at(&hands, limits);
    let wild = Rate {
        lin: Vector3::new(50.0, -20.0, 9.0),
        ang: Vector3::new(0.0, 7.0, -3.0),
    };
    let dt = 0.001;
    for _ in 0..100 {
        let before = *d.poses();
        d.integrate(&[wild, Rate::default()], &hands, dt);
        let after = *d.poses();
        let moved = (after[0].0 - before[0].0).norm();
        let turned = after[0].1.angle_to(&before[0].1);
        assert!(moved <= limits.speed_max_m_per_s * dt + 1e-12, "{moved}");
        assert!(turned <= limits.rate_max_rad_per_s * dt + 1e-9, "{turned}");
        assert!(moved > 0.99 * limits.speed_max_m_per_s * dt);
        assert_eq!(after[1], before[1]);
    }
    // The leash: a hand that does not follow keeps its input within the leash.
    let mut tight = RateDevice::at(&hands, MICE);
    for _ in 0..2000 {
        tight.integrate(&[wild, wild], &hands, dt);
    }
    assert!((tight.poses()[0].0 - hands[0].pos).norm() <= MICE.leash_m + 1e-12);
}

#[test]
fn kinesthetic_teaching_takes_what_the_person_and_the_arm_take() {
    // The same task by hand: measured on the session's clock until the person sees it done,
    // so that a slower or less attentive person takes longer (or fails), which a script of
    // fixed length could not show.
    let quick = attempt(typical(), Method::Kinesthetic);
    assert_eq!(quick.failure, None, "{:?}", quick.verdict);
    let slow = attempt(
        Person {
            fitts_b_s_per_bit: 0.24,
            reaction_s: 0.4,
            ..typical()
        },
        Method::Kinesthetic,
    );
    // The slow person reacts 0.15 s later and takes 0.12 s more per bit of each aimed movement;
    // a script of fixed length would take exactly as long (1.0×). Many of their aimed movements
    // overlap (two hands, corrections during a movement), so not all of it adds up: measured
    // 19.1 s against 16.4 s (1.16×); at least 10 % more is required.
    assert!(
        slow.failure.is_some() || slow.duration_s > quick.duration_s * 1.1,
        "slow: {:.1} s {:?}, quick: {:.1} s",
        slow.duration_s,
        slow.failure,
        quick.duration_s
    );
    // Dragging the arms takes force: the hands pushed, within their limit.
    let limit = setup().2.teacher.force_max;
    assert!(quick.effort.work_j > 0.5 && quick.effort.peak_force_n <= limit + 1e-9);
    assert!(quick.movements >= 16, "{} movements", quick.movements);
}

#[test]
fn the_reflex_stops_a_kinesthetic_demonstration_as_it_stops_teleoperation() {
    // Each hand dragged 10 cm past the centre line towards the other arm: the plates meet on
    // the way, and the reflex the teleoperated arms have stops the arms in teaching mode too.
    let scene = setup();
    let c = crate_center(&scene.0).unwrap();
    let rot = |s: Side| {
        UnitQuaternion::from_euler_angles(s.y_sign() * std::f64::consts::FRAC_PI_2, 0.0, 0.0)
    };
    let plans = Side::BOTH.map(|s| {
        let pos = Vector3::new(c.x - 0.15, -0.1 * s.y_sign(), c.z + 0.35);
        vec![SubGoal::Reach { pos, rot: rot(s) }]
    });
    for method in [Method::Kinesthetic, Method::Teleoperation] {
        let t = attempt_in(&scene, typical(), method, Some(plans.clone()));
        assert_eq!(
            t.failure,
            Some(task::Cause::SelfCollision),
            "{}: {:?} after {:.1} s",
            method.name(),
            t.failure,
            t.duration_s
        );
    }
}

/// Runs the teleop scene with both arms at home, each attractor moved at `rates(t)` through a
/// rate device for `seconds`, the reflex watched with joint margin `margin` (rad); returns the
/// first reflex seen.
fn drive(seconds: f64, margin: f64, rates: impl Fn(f64) -> [Rate; 2]) -> Option<Reflex> {
    let (model, mut params, _) = setup();
    params.extra_time_s = seconds;
    let c = crate_center(&model).unwrap();
    let mut s = Session::new(
        &model,
        &Side::BOTH,
        vec![None, None],
        Teacher::idle(),
        params,
    )
    .unwrap();
    // The box out of the way.
    s.move_to(&Side::BOTH.map(|sd| Some(crate_home(sd, c))))
        .unwrap();
    s.place_object(Vector3::new(0.9, 0.0, 0.14), 0.0).unwrap();
    s.watch_safety(margin);
    let mut device: Option<RateDevice> = None;
    let mut seen = None;
    let mut last = 0.0;
    s.run_with(|obs, _, world| {
        if obs.reflex.is_some() {
            seen = obs.reflex;
            return Flow::Stop;
        }
        let limits = InputLimits {
            speed_max_m_per_s: 1.0,
            ..MICE
        };
        let device = device.get_or_insert_with(|| RateDevice::at(&obs.hands, limits));
        device.integrate(&rates(obs.t_s), &obs.hands, obs.t_s - last);
        last = obs.t_s;
        for (i, (p, r)) in device.poses().iter().enumerate() {
            world.set_attractor(i, *p, *r);
        }
        if obs.t_s >= seconds {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })
    .unwrap();
    seen
}

#[test]
fn the_reflex_sees_the_arms_collide_and_a_joint_at_its_limit_and_nothing_else() {
    // Both hands towards the centre line at 0.15 m/s: the left one (y < 0) along +y.
    let inward = |t: f64, stop: f64| {
        let v = if t < stop { 0.15 } else { 0.0 };
        [
            Rate {
                lin: Vector3::new(0.0, v, 0.0),
                ang: Vector3::zeros(),
            },
            Rate {
                lin: Vector3::new(0.0, -v, 0.0),
                ang: Vector3::zeros(),
            },
        ]
    };
    // The hands start about 0.9 m apart: 4 s meets them, 1.5 s leaves them 0.45 m apart.
    assert_eq!(
        drive(6.0, 0.05, |t| inward(t, 6.0)),
        Some(Reflex::SelfCollision)
    );
    assert_eq!(drive(3.0, 0.05, |t| inward(t, 1.5)), None);
    // The left wrist turned about the plate's normal (world y) at 0.4 rad/s: joint 7 (range
    // ±2.90 rad, from −0.86) is pushed into the controller's repulsion band (0.1 rad) within
    // 16 s, which a reflex watching that band sees; half a radian does not.
    let turn = |t: f64, stop: f64| {
        let w = if t < stop { 0.4 } else { 0.0 };
        [
            Rate {
                lin: Vector3::zeros(),
                ang: Vector3::new(0.0, w, 0.0),
            },
            Rate::default(),
        ]
    };
    assert_eq!(
        drive(16.0, 0.1, |t| turn(t, 16.0)),
        Some(Reflex::JointLimit)
    );
    assert_eq!(drive(3.0, 0.1, |t| turn(t, 1.25)), None);
}

#[test]
fn the_paired_t_test_is_the_one_sample_test_on_the_differences() {
    // Three pairs: differences 2, 3, 6; Student-t with 2 degrees of freedom has the closed
    // form F(t) = 1/2 + t / (2 √(2 + t²)).
    let a = [10.0, 12.0, 15.0];
    let b = [8.0, 9.0, 9.0];
    let d = [2.0, 3.0, 6.0];
    let mean = d.iter().sum::<f64>() / 3.0;
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let t = mean / (sd / 3f64.sqrt());
    let cdf = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
    let r = paired_t_test(&a, &b).unwrap();
    assert!((r.t - t).abs() < 1e-12, "{} vs {t}", r.t);
    assert_eq!(r.df, 2.0);
    assert!(
        (r.p_one_sided - (1.0 - cdf)).abs() < 1e-9,
        "{}",
        r.p_one_sided
    );
    assert!((r.p_two_sided - 2.0 * (1.0 - cdf)).abs() < 1e-9);
    // Swapping the samples flips the sign and the one-sided p.
    let s = paired_t_test(&b, &a).unwrap();
    assert!((s.t + t).abs() < 1e-12 && (s.p_one_sided - cdf).abs() < 1e-9);
    // Two pairs: 1 degree of freedom, F(t) = 1/2 + atan(t)/π.
    let r = paired_t_test(&[3.0, 7.0], &[1.0, 2.0]).unwrap();
    let m = 3.5;
    let sd = (((2.0f64 - m).powi(2) + (5.0f64 - m).powi(2)) / 1.0).sqrt();
    let t = m / (sd / 2f64.sqrt());
    assert!((r.t - t).abs() < 1e-12);
    assert!((r.p_one_sided - (0.5 - t.atan() / std::f64::consts::PI)).abs() < 1e-9);
    // No variation, or unequal lengths: no test.
    assert!(paired_t_test(&[2.0, 3.0], &[1.0, 2.0]).is_none());
    assert!(paired_t_test(&[2.0, 3.0], &[1.0]).is_none());
}

#[test]
fn jobs_do_not_change_a_byte() {
    let bin = env!("CARGO_BIN_EXE_simple");
    let (a, b) = (scratch("j1"), scratch("j2"));
    for (dir, jobs) in [(&a, "1"), (&b, "2")] {
        let o = Command::new(bin)
            .args(["run", "user_teleop", "--quick", "--jobs", jobs])
            .args([
                "--set",
                "protocol.operators=2",
                "--set",
                "protocol.executions=1",
            ])
            .args(["--set", "protocol.max_restarts=0"])
            .args(["--set", "protocol.attempt_limit_s=25.0", "--out"])
            .arg(dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in [
        "user_teleop.csv",
        "attempts.csv",
        "user_teleop.svg",
        "manifest.json",
        "tests.csv",
    ] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert!(x.is_ok(), "no {f}");
        assert!(
            x.unwrap() == y.unwrap(),
            "{f} differs between --jobs 1 and 2"
        );
    }
    let csv = std::fs::read_to_string(a.join("user_teleop.csv")).unwrap();
    assert!(csv.starts_with("operator,method,order,attention,fitts_a_s"));
    let tests = std::fs::read_to_string(a.join("tests.csv")).unwrap();
    assert!(tests.starts_with("test,one_sided_hypothesis,statistic_name,statistic,df"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
}

#[test]
fn a_hand_too_weak_for_the_arm_makes_teleoperation_the_faster_method() {
    // The same person both ways. With a 50 N hand kinesthetic teaching is the faster: the
    // mice move the attractors at most 0.1 m/s. With a 15 N hand the arm's inertia and
    // friction in teaching mode and the 30 N squeeze the box needs are more than the hand
    // gives: kinesthetic teaching fails or is the slower, so the direction is not wired in.
    let strong = setup();
    let tele = attempt_in(&strong, typical(), Method::Teleoperation, None);
    let kin = attempt_in(&strong, typical(), Method::Kinesthetic, None);
    assert_eq!((tele.failure, kin.failure), (None, None));
    assert!(
        kin.duration_s < tele.duration_s,
        "kinesthetic {:.1} s, teleoperation {:.1} s",
        kin.duration_s,
        tele.duration_s
    );
    let weak = setup_with(|c| c.teacher.force_max = 15.0);
    let kin_weak = attempt_in(&weak, typical(), Method::Kinesthetic, None);
    assert!(
        kin_weak.failure.is_some() || kin_weak.duration_s > tele.duration_s,
        "a 15 N hand: {:.1} s {:?}, teleoperation {:.1} s",
        kin_weak.duration_s,
        kin_weak.failure,
        tele.duration_s
    );
    assert!(kin_weak.effort.peak_force_n <= 15.0 + 1e-9);
}

#[test]
fn failed_kinesthetic_attempts_are_restarted_up_to_the_cap() {
    // An 8 N hand cannot take the box by hand: every kinesthetic attempt fails visibly and
    // is restarted until the cap; the same participant still teaches by teleoperation.
    let (model, _, cfg) = setup_with(|c| {
        c.teacher.force_max = 8.0;
        c.protocol.max_restarts = 2;
        c.protocol.attempt_limit_s = 40.0;
        c.protocol.executions = 0;
    });
    let o = teleop::run_operator(&model, &cfg, 0).unwrap();
    let of = |m: Method| o.methods.iter().find(|x| x.method == m).unwrap();
    let kin = of(Method::Kinesthetic);
    assert_eq!(kin.attempts.len(), 3, "{kin:?}");
    assert!(!kin.taught() && kin.attempts.iter().all(|a| a.failure.is_some()));
    assert!(kin.attempts.iter().all(|a| a.peak_force_n <= 8.0 + 1e-9));
    assert!(
        of(Method::Teleoperation).taught(),
        "{:?}",
        of(Method::Teleoperation)
    );
}

#[test]
fn force_feedback_keeps_a_one_hand_at_a_time_person_from_dropping_the_box() {
    // A person who moves one hand at a time: by hand, they feel the box pull the other plate
    // and move it too; without that feedback (the control), the plate they do not attend to
    // stays behind, as it does with the mice.
    let one = Person {
        attention: Attention::OneAtATime,
        dwell_s: 2.5,
        ..typical()
    };
    let felt = attempt_in(&setup(), one, Method::Kinesthetic, None);
    assert_eq!(felt.failure, None, "{:?}", felt.verdict);
    let numb = setup_with(|c| c.interfaces.hand_force_feedback = false);
    let unfelt = attempt_in(&numb, one, Method::Kinesthetic, None);
    assert!(
        unfelt.failure.is_some() || unfelt.duration_s > felt.duration_s * 1.2,
        "without feedback {:.1} s {:?}, with {:.1} s",
        unfelt.duration_s,
        unfelt.failure,
        felt.duration_s
    );
}
