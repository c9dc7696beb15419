//! The §V-D user-study proxy (simulated operators, not people): teleoperation as an input
//! (rate bounds, attention, the robot's safety reflex) and the study's t-test and determinism.

use std::path::PathBuf;
use std::process::Command;

use nalgebra::{UnitQuaternion, Vector3};

use simple_bimanual::execution::teleop::RateDevice;
use simple_bimanual::execution::{Flow, Session, SessionParams};
use simple_bimanual::experiment::bimanual::compile;
use simple_bimanual::experiment::bimanual::crate_async::{crate_center, crate_home};
use simple_bimanual::experiment::bimanual::user_teleop::{self, paired_t_test, task};
use simple_bimanual::experiment::config;
use simple_bimanual::experiment::Plan;
use simple_bimanual::mujoco::Model;
use simple_bimanual::rng::Rng;
use simple_bimanual::robot::Side;
use simple_bimanual::teacher::teleop::{Ability, Attention, Operator, Rate, SubGoal};
use simple_bimanual::teacher::{Observation, Reflex, Teacher};

/// The study's scene, session parameters and configuration.
fn setup() -> (Model, SessionParams, user_teleop::UserTeleopConfig) {
    let plan = Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 50.0,
    };
    let cfg = user_teleop::default_config(&plan);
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

/// One teleoperation attempt with `ability`, the box at its nominal spot.
fn teleoperate(ability: Ability) -> task::Taught {
    let (model, params, cfg) = setup();
    let c = crate_center(&model).unwrap();
    let criteria = task::criteria(&cfg.scene, 0.05, 10f64.to_radians(), 0.02);
    let plans = Side::BOTH.map(|s| task::plan(s, c, &cfg.scene, &cfg.plan));
    let op = Operator::new(ability, plans, Rng::for_unit(0, "test-operator", 0));
    task::teleoperation(&model, &params, op, (c, criteria), 120.0, 0.05).unwrap()
}

#[test]
fn attending_to_both_arms_succeeds_and_one_at_a_time_is_slower_or_fails() {
    let both = teleoperate(Ability::default());
    assert_eq!(both.failure, None, "{:?}", both.verdict);
    let one = teleoperate(Ability {
        attention: Attention::OneAtATime,
        ..Ability::default()
    });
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
    let bound = Ability::default().speed_m_s;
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
fn rate_commands_stay_within_the_bounds_whatever_the_noise() {
    let a = Ability {
        noise: 2.0,
        speed_m_s: 0.07,
        rate_rad_s: 0.3,
        ..Ability::default()
    };
    let far = SubGoal::Reach {
        pos: Vector3::new(5.0, 5.0, 5.0),
        rot: UnitQuaternion::from_euler_angles(2.0, 0.0, 0.0),
    };
    let mut op = Operator::new(a, [vec![far], vec![far]], Rng::for_unit(1, "noise", 0));
    let mut obs = Observation::for_arms(2);
    let mut moved = 0.0;
    for k in 0..2000 {
        obs.t_s = k as f64 * 0.001;
        for r in op.rates(&obs) {
            assert!(r.lin.norm() <= a.speed_m_s + 1e-12 && r.ang.norm() <= a.rate_rad_s + 1e-12);
            moved += r.lin.norm();
        }
    }
    assert!(moved > 0.0);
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
        let device = device.get_or_insert_with(|| RateDevice::at(&obs.hands));
        device.integrate(&rates(obs.t_s), &obs.hands, obs.t_s - last);
        last = obs.t_s;
        for (i, (p, r)) in device.attractors().iter().enumerate() {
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

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("simple-teleop-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn jobs_do_not_change_a_byte() {
    let bin = env!("CARGO_BIN_EXE_simple");
    let (a, b) = (temp("j1"), temp("j2"));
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
    ] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert!(x.is_ok(), "no {f}");
        assert!(
            x.unwrap() == y.unwrap(),
            "{f} differs between --jobs 1 and 2"
        );
    }
    let csv = std::fs::read_to_string(a.join("user_teleop.csv")).unwrap();
    assert!(csv.starts_with("operator,method,order,attention,speed_max_m_per_s"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
}
