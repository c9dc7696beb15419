//! One simulated person everywhere (issue 32): the corrections of the dual-arm studies act on
//! what the person sees (late by their reaction time, at their rate, off by their perception
//! error) with the thresholds they can tell apart, and their pace eases off when the arm
//! resists past their comfort force. Each test holds a control that shows the mechanism is
//! what makes the difference: without it, the assertion fails.

use nalgebra::{UnitQuaternion, Vector3};

use simple_bimanual::execution::Phase;
use simple_bimanual::experiment::bimanual::crate_async::{
    crate_center, crate_home, crate_strokes, CrateAsync,
};
use simple_bimanual::experiment::bimanual::crate_task::{
    crate_criteria, crate_target, run_crate, CRATE_BODY, CRATE_LIFT_M,
};
use simple_bimanual::experiment::bimanual::objects::place_free_body;
use simple_bimanual::experiment::bimanual::teaching::{teach, teacher, Stroke};
use simple_bimanual::experiment::bimanual::{self, DualArmTask};
use simple_bimanual::experiment::user_studies::corrections::{self, task, PairSetup};
use simple_bimanual::experiment::Plan;
use simple_bimanual::policy::ArmDemo;
use simple_bimanual::rng::Rng;
use simple_bimanual::robot::Side;
use simple_bimanual::teacher::{
    Correction, HandParams, HandView, KeepInStep, ObjectView, Observation, Perception, Person,
    Teacher,
};

/// A person who sees exactly and at every cycle but `reaction_s` late.
fn late_by(reaction_s: f64) -> Person {
    Person {
        reaction_s,
        look_s: 0.0,
        position_sd_m: 0.0,
        relative_sd_m: 0.0,
        ..Person::default()
    }
}

/// The first time any arm's hand force exceeds 2 N in the execution phase of a log, s.
fn first_grip_s(log: &[simple_bimanual::execution::LogRow]) -> Option<f64> {
    log.iter()
        .filter(|r| r.phase == Phase::Execute && r.f_ext_n > 2.0)
        .map(|r| r.t_s)
        .reduce(f64::min)
}

#[test]
fn a_person_with_a_longer_reaction_time_starts_the_hold_correspondingly_later() {
    // crate_async's two single-arm demonstrations (the right arm slower), by an ideal hand.
    let mut config = DualArmTask::config(
        &CrateAsync,
        &Plan {
            quick: true,
            seed: 0,
            log_rate_hz: 1000.0,
        },
    );
    config.people.ideal = true;
    let model = bimanual::compile(config.scene.low()).expect("the crate scene compiles");
    let taught = config.correction_session(CRATE_BODY.0);
    let c = crate_center(&model).expect("the crate");
    let size = config.scene.crate_box.size;
    let target = crate_target(size[2]);
    let mut rng = Rng::for_unit(0, "person_test", 0);
    let mut demos: Vec<ArmDemo> = Vec::new();
    for (side, scale) in [(Side::Right, 0.7), (Side::Left, 1.0)] {
        let t = teacher(&mut rng, config.teacher, scale, None);
        let strokes = crate_strokes(side, c, size[1], -0.003, CRATE_LIFT_M, target);
        let mut which: [Option<&[Stroke]>; 2] = [None, None];
        which[side.index()] = Some(&strokes);
        let home = [Side::Left, Side::Right].map(|s| Some(crate_home(s, c)));
        let (rec, _) = teach(&model, &taught, t, home, which, |s| {
            Ok(place_free_body(s, CRATE_BODY.1, c)?)
        })
        .expect("a demonstration");
        demos.push(rec.arm(side).cloned().expect("the demonstrated arm"));
    }
    let policy = [demos[1].clone(), demos[0].clone()];
    let criteria = crate_criteria(target, &config.protocol, 0.5);
    // The same correction (hold the early plate from 8 cm off the crate), by people who differ
    // only in how late they see; and by the ideal observer.
    let hold_at = |person: Option<Person>| {
        let mut r = Rng::for_unit(0, "person_test/teacher", 0);
        let mut t = Teacher::new(config.teacher, Vec::new(), &mut r);
        if let Some(p) = person {
            t = t.with_person(p, &mut r);
        }
        let corrections: Vec<Box<dyn Correction>> = vec![Box::new(KeepInStep::new(0.08))];
        let a = run_crate(&model, &taught, &policy, (t, corrections), c, criteria)
            .expect("the correction run");
        first_grip_s(&a.result.log).expect("the early arm is gripped")
    };
    let ideal = hold_at(None);
    let soon = hold_at(Some(late_by(0.2)));
    let late = hold_at(Some(late_by(0.45)));
    eprintln!("first grip: ideal {ideal:.3} s, 0.2 s late {soon:.3} s, 0.45 s late {late:.3} s");
    // Until the grip the runs are the same simulation: the grip comes exactly the reaction
    // time after the ideal observer's (within 2 cycles of the log's 1 ms, the force's rise).
    assert!((soon - ideal - 0.2).abs() < 0.002, "{soon} vs {ideal}");
    assert!((late - soon - 0.25).abs() < 0.002, "{late} vs {soon}");
}

/// Two hands at the faces of a 0.2 m cube centred at (0, 0, 0.1), the left `lead_m` higher,
/// both moving at `vz` m/s, at time `t`.
fn beside(t: f64, z: f64, lead_m: f64, vz: f64) -> Observation {
    let hand = |y: f64, dz: f64| HandView {
        pos: Vector3::new(0.0, y, 0.1 + z + dz),
        rot: UnitQuaternion::identity(),
        vel: Vector3::new(0.0, 0.0, vz),
        omega: Vector3::zeros(),
    };
    Observation {
        t_s: t,
        hands: vec![hand(-0.1, lead_m), hand(0.1, 0.0)],
        object: Some(ObjectView {
            pos: Vector3::new(0.0, 0.0, 0.1 + z),
            half: [0.1, 0.1, 0.1],
            ..ObjectView::default()
        }),
        touching: vec![true; 2],
        felt: vec![Vector3::zeros(); 2],
        reflex: None,
    }
}

/// Whether `person` (fitted: their correction takes its thresholds from them) holds a hand
/// during a lift in which the left hand runs 5 mm ahead, with a task that wants the hands
/// within 3 mm of each other.
fn holds_a_5mm_drift(person: Person, fitted: bool) -> bool {
    let mut eyes = Perception::new(person, Rng::for_unit(7, "person_test/eyes", 0));
    let mut keep = KeepInStep::new(0.03);
    keep.drift_m = 0.003;
    keep.caught_up_m = 0.001;
    if fitted {
        keep.fit(&person);
    }
    let mut teacher = Teacher::idle();
    let mut held = false;
    for k in 0..=3000 {
        let t = k as f64 * 1e-3;
        // At rest together for 0.5 s (the arrival), then lifted at 0.1 m/s, the left 5 mm
        // ahead from the start of the lift on.
        let obs = if t < 0.5 {
            beside(t, 0.0, 0.0, 0.0)
        } else {
            beside(t, 0.1 * (t - 0.5), 0.005, 0.1)
        };
        if let Some(seen) = eyes.look(&obs) {
            keep.step(seen, &mut teacher);
        }
        held |= teacher.touching(0, t) || teacher.touching(1, t);
    }
    held
}

#[test]
fn a_person_who_cannot_see_a_5mm_drift_does_not_correct_one() {
    let person = |relative_sd_m: f64| Person {
        reaction_s: 0.2,
        look_s: 0.25,
        position_sd_m: 2.0 * relative_sd_m,
        relative_sd_m,
        ..Person::default()
    };
    // Tells apart 1 mm: sees the 5 mm drift and holds the leading hand.
    assert!(holds_a_5mm_drift(person(0.0005), true));
    // Tells apart 8 mm (2 × 4 mm): the same drift goes unseen, and nobody is held.
    assert!(!holds_a_5mm_drift(person(0.004), true));
    // The control: the same person, their correction deciding at the task's 3 mm as an ideal
    // observer would, does hold; so it is the threshold of what they see that keeps them off.
    assert!(holds_a_5mm_drift(person(0.004), false));
}

#[test]
fn a_redemonstration_keeps_below_the_hands_limit_when_the_comfort_force_is_below_it() {
    let mut config = corrections::default_config(&Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 10.0,
    });
    let limit = 40.0;
    config.teachers.force_max_n = [limit, limit];
    config.teachers.grip_stiffness_n_per_m = [3000.0, 3000.0];
    let model = bimanual::compile(config.scene_params()).expect("the scene compiles");
    let setup = PairSetup {
        model: &model,
        nominal: config.nominal_start(),
        teacher: 0,
        waypoints: 0,
    };
    let hand = HandParams {
        force_max: limit,
        ..HandParams::default()
    };
    let peak = |config: &corrections::CorrConfig| {
        let mut safety = task::Safety::default();
        let (_, effort) = task::first_demonstration(&setup, config, hand, &mut safety)
            .expect("the demonstration runs");
        effort.peak_force_n
    };
    // The control: a hand that keeps its pace whatever it feels pushes to its limit.
    config.people.ideal = true;
    let at_pace = peak(&config);
    // A person who eases off past 20 N.
    config.people.ideal = false;
    config.people.comfort_force_n = [20.0, 20.0];
    let eased = peak(&config);
    eprintln!("peak hand force: at pace {at_pace:.2} N, easing off past 20 N {eased:.2} N");
    assert!(at_pace > 0.999 * limit, "{at_pace} N");
    // Below the limit by more than the 0.1 % that `peak_at_force_limit` allows: set by the task
    // (the 30 N squeeze and what the arm resists with), not by the cap.
    assert!(eased < 0.98 * limit, "{eased} N");
}
