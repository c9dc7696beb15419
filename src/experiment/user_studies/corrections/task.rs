//! One (teacher, task) pair of the corrections study: the box squeezed between the plates and
//! put on the crate, demonstrated from the box's nominal start; the box then starts offset; the
//! original policy there (the negative control); then both ways of teaching the new start,
//! each from the original policy and the same person: correction rounds while an execution
//! visibly fails ([`correct_until_success`]), or new demonstrations from the new start while
//! an execution visibly fails; each way's final policy executed with the box put back by hand.

use nalgebra::Vector3;

use super::config::{CorrConfig, BOX_BODY};
use super::outcome::{Abilities, Method, MethodOutcome, PairOutcome};
use crate::execution::{HandEffort, SessionParams, SessionResult};
use crate::experiment::bimanual::crate_async::grasp_failed;
use crate::experiment::bimanual::crate_task::{plate_facing, run_crate};
use crate::experiment::bimanual::objects::{jitter, place_free_body};
use crate::experiment::bimanual::outcome::TrialOutcome;
use crate::experiment::bimanual::rounds::{correct_until_success, Attempt, Replays};
use crate::experiment::bimanual::teaching::both;
use crate::experiment::bimanual::teaching::{teach, teacher, Pose, Stroke};
use crate::experiment::bimanual::TaskError;
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::{
    failure_names, AlignWithObject, Correction, Criteria, HandParams, Person, PressInward, Teacher,
    Verdict, Waypoint,
};

/// The plates aim this far outside the box's faces before closing in on it, m.
const APPROACH_GAP_M: f64 = 0.08;

/// The sum of both arms' efforts in one session: engaged time is the longer of the two
/// hands' (the person holds both at once), work and touched paths add, the peak is the larger.
pub fn session_effort(result: &SessionResult) -> HandEffort {
    result
        .effort
        .iter()
        .fold(HandEffort::default(), |a, e| HandEffort {
            engaged_s: a.engaged_s.max(e.engaged_s),
            ..a.plus(e)
        })
}

/// A hand moving slower than this looks still, m/s (1 cm/s).
const STILL_M_S: f64 = 0.01;

/// When the task of a session ended as a person sees it: the last moment either plate moved
/// (faster than 1 cm/s between two recorded samples), s of session time.
pub fn task_end_s(result: &SessionResult) -> f64 {
    let mut end: f64 = 0.0;
    for path in &result.paths {
        for w in path.windows(2) {
            let dt = w[1].0 - w[0].0;
            if dt > 0.0 && (w[1].1 - w[0].1).norm() / dt > STILL_M_S {
                end = end.max(w[1].0);
            }
        }
    }
    end
}

/// The span of a session that the person spends on the task: from their first touch to the
/// task's end ([`task_end_s`]), s (0 if they never touched).
pub fn session_span_s(result: &SessionResult) -> f64 {
    let first = session_effort(result).first_touch_s;
    first.map_or(0.0, |f| (task_end_s(result) - f).max(0.0))
}

/// The strokes of one arm's demonstration: from beside the box at `c` (its centre, world),
/// bring the plate onto its face and squeeze it with `squeeze_n` N (the hand gives along the
/// squeeze and holds the force, [`Stroke::Squeeze`]), lift it to `carry_z`, pass the box
/// through `via` (its centre's x, y at the carrying height, in order), lower it onto the crate
/// at `place` (where its centre should end), stop squeezing, open, and back away.
pub fn box_strokes(
    side: Side,
    (c, width): (Vector3<f64>, f64),
    squeeze_n: f64,
    carry_z: f64,
    via: &[[f64; 2]],
    place: Vector3<f64>,
) -> Vec<Stroke> {
    let sy = side.y_sign();
    let half = width / 2.0;
    let rot = Some(plate_facing(side));
    let at = |x: f64, y0: f64, gap: f64, z: f64| {
        Stroke::Move(Waypoint {
            pos: Vector3::new(x, y0 + sy * (half + gap), z),
            rot,
        })
    };
    let inward = Vector3::new(0.0, -sy, 0.0);
    let mut s = vec![
        at(c.x, c.y, 0.12, c.z + 0.08),
        at(c.x, c.y, APPROACH_GAP_M, c.z),
        at(c.x, c.y, 0.0, c.z),
        Stroke::Squeeze(Some((inward, squeeze_n))),
        Stroke::Dwell(0.6),
        at(c.x, c.y, 0.0, carry_z),
    ];
    for w in via {
        s.push(at(w[0], w[1], 0.0, carry_z));
    }
    s.extend([
        at(place.x, place.y, 0.0, carry_z),
        at(place.x, place.y, 0.0, place.z + 0.003),
        Stroke::Dwell(0.6),
        Stroke::Squeeze(None),
        at(place.x, place.y, 0.10, place.z),
        at(place.x + 0.08, place.y, 0.16, place.z + 0.12),
    ]);
    s
}

/// Where the plates wait before a demonstration, near the box's nominal start.
fn home(side: Side, nominal: Vector3<f64>) -> Pose {
    (
        Vector3::new(nominal.x - 0.1, side.y_sign() * 0.42, nominal.z + 0.2),
        plate_facing(side),
    )
}

/// What one pair needs besides its configuration.
pub struct PairSetup<'a> {
    /// The scene.
    pub model: &'a Model,
    /// The box's nominal centre.
    pub nominal: Vector3<f64>,
    /// The teacher's index (names its random streams).
    pub teacher: usize,
    /// The task: how many via points.
    pub waypoints: usize,
}

/// A kinesthetic demonstration of the task by `hand` with the box at `c`: the recording's
/// two arms, and the session's result.
fn demonstrate(
    setup: &PairSetup,
    config: &CorrConfig,
    session: &SessionParams,
    hand: HandParams,
    rng: &mut Rng,
    c: Vector3<f64>,
) -> Result<([ArmDemo; 2], SessionResult), TaskError> {
    let task = &config.task;
    let size = config.scene.box_size_m;
    let place = config.place_target();
    let via = &task.via_m[..setup.waypoints.min(task.via_m.len())];
    let strokes: Vec<Vec<Stroke>> = Side::BOTH
        .iter()
        .map(|&s| {
            box_strokes(
                s,
                (c, size[1]),
                task.demo_squeeze_n,
                place.z + task.carry_clearance_m,
                via,
                place,
            )
        })
        .collect();
    let t = teacher(rng, hand, 1.0, person(config, setup).as_ref());
    let home = Side::BOTH.map(|s| Some(home(s, setup.nominal)));
    let (rec, res) = teach(
        setup.model,
        session,
        t,
        home,
        [Some(&strokes[0]), Some(&strokes[1])],
        |s| Ok(place_free_body(s, BOX_BODY.1, c)?),
    )?;
    Ok((both(&rec)?, res))
}

/// What a person does about a failed execution of the box task: plates that met the box off
/// its centre (along the plates, by more than `align_min_m`) are steered onto it; a grasp that
/// failed also gets a press. Nothing for other failures.
fn choose(config: &CorrConfig, last: &Verdict) -> Vec<Box<dyn Correction>> {
    let mut out: Vec<Box<dyn Correction>> = Vec::new();
    if let Some(off) = last.arrival_offset_m {
        if off[0].hypot(off[1]) > config.task.align_min_m {
            if let Some(mut a) = AlignWithObject::along(off) {
                a.ramp_s = config.task.ramp_s;
                a.off_m = config.task.let_go_lift_m;
                out.push(Box::new(a));
            }
        }
    }
    if grasp_failed(last) || last.arrived_s.iter().any(Option::is_none) {
        out.push(Box::new(PressInward::beside(
            config.task.press_force_n,
            0.15,
        )));
    }
    out
}

/// The teacher's person (the same in every pair of theirs: `user_corrections/person` at the
/// teacher's index), None with `people.ideal`.
pub fn person(config: &CorrConfig, setup: &PairSetup) -> Option<Person> {
    let mut rng = Rng::for_unit(
        config.protocol.seed,
        "user_corrections/person",
        setup.teacher as u64,
    );
    config.people.draw_person(&mut rng)
}

/// A pair's random streams: `user_corrections/<part>` at the pair's index.
fn stream(config: &CorrConfig, setup: &PairSetup, part: &str) -> Rng {
    let unit = (setup.teacher * 100 + setup.waypoints) as u64;
    Rng::for_unit(
        config.protocol.seed,
        &format!("user_corrections/{part}"),
        unit,
    )
}

/// Where the box starts after the first demonstration, world, m.
pub fn moved_start(setup: &PairSetup, config: &CorrConfig) -> Vector3<f64> {
    setup.nominal + Vector3::new(config.task.offset_m[0], config.task.offset_m[1], 0.0)
}

/// The first demonstration by `hand`, from the box's nominal start: the policy and the
/// hands' effort.
pub fn first_demonstration(
    setup: &PairSetup,
    config: &CorrConfig,
    hand: HandParams,
    safety: &mut Safety,
) -> Result<([ArmDemo; 2], HandEffort), TaskError> {
    let mut rng = stream(config, setup, "demo");
    let (policy, res) = demonstrate(
        setup,
        config,
        &config.session(),
        hand,
        &mut rng,
        setup.nominal,
    )?;
    safety.add(setup, "demonstration", &res);
    Ok((policy, session_effort(&res)))
}

/// The safety rows of a pair's sessions, named `w<waypoints>/<method>/<run>`.
#[derive(Default)]
pub struct Safety(pub Vec<crate::experiment::safety::SafetyRow>);

impl Safety {
    fn add(&mut self, setup: &PairSetup, run: &str, result: &crate::execution::SessionResult) {
        self.0.extend(crate::experiment::safety::session_rows(
            Some(setup.teacher),
            &format!("w{}/{run}", setup.waypoints),
            result,
        ));
    }
}

/// One run of `policy` with the box at `at`, `teacher` and their behaviours acting.
fn run_at(
    setup: &PairSetup,
    config: &CorrConfig,
    policy: &[ArmDemo; 2],
    (teacher, behaviours): (Teacher, Vec<Box<dyn Correction>>),
    at: Vector3<f64>,
) -> Result<Attempt, TaskError> {
    run_crate(
        setup.model,
        &config.session(),
        policy,
        (teacher, behaviours),
        at,
        config.criteria(),
    )
}

/// What teaching the new start one way gave: the outcome, the final policy, and the
/// uncorrected execution it started from (the negative control).
pub struct Taught {
    /// The method's outcome (its executions: the teacher's last check only).
    pub outcome: MethodOutcome,
    /// The final policy.
    pub policy: [ArmDemo; 2],
    /// The original policy at the new start.
    pub control: Verdict,
}

/// Correcting `original` at the new start with `hand`: rounds while the execution visibly
/// fails, up to `protocol.max_rounds`.
pub fn correct(
    setup: &PairSetup,
    config: &CorrConfig,
    original: &[ArmDemo; 2],
    hand: HandParams,
    safety: &mut Safety,
) -> Result<Taught, TaskError> {
    let moved = moved_start(setup, config);
    let mut effort = HandEffort::default();
    let mut span_s = 0.0;
    let mut scratch = TrialOutcome::new(usize::MAX);
    let mut rng = stream(config, setup, "correct");
    let rounds = correct_until_success(
        config.protocol.max_rounds,
        original.clone(),
        &mut scratch,
        Replays {
            scene: "user_corrections",
            uncorrected: "uncorrected, the box moved",
        },
        // Every run at the moved start: the study compares the two ways of teaching there.
        |pol, t, b, _| {
            let teaching = !b.is_empty();
            let a = run_at(setup, config, pol, (t, b), moved)?;
            if teaching {
                effort = effort.plus(&session_effort(&a.result));
                span_s += session_span_s(&a.result);
            }
            Ok(a)
        },
        || teacher(&mut rng, hand, 1.0, person(config, setup).as_ref()),
        |last| choose(config, last),
    )?;
    for mut row in std::mem::take(&mut scratch.safety) {
        row.trial = Some(setup.teacher);
        row.run = format!("w{}/correct/{}", setup.waypoints, row.run);
        safety.0.push(row);
    }
    let outcome = MethodOutcome {
        method: Method::Correct,
        rounds: rounds.rounds.len(),
        capped: rounds.capped,
        behaviours: rounds.kinds(),
        effort,
        span_s,
        accepted: rounds.last.success(),
        last_failures: failure_names(&rounds.last.failures),
        executions: vec![(rounds.last.success(), rounds.last.error_m)],
    };
    Ok(Taught {
        outcome,
        policy: rounds.policy,
        control: rounds.control,
    })
}

/// Re-demonstrating the whole task from the new start with `hand`, while the execution of
/// the latest policy visibly fails (`control`: the original policy's, which starts it), up to
/// `protocol.max_rounds` demonstrations.
pub fn redemonstrate(
    setup: &PairSetup,
    config: &CorrConfig,
    (original, control): (&[ArmDemo; 2], &Verdict),
    hand: HandParams,
    safety: &mut Safety,
) -> Result<Taught, TaskError> {
    let moved = moved_start(setup, config);
    let mut rng = stream(config, setup, "redemo");
    let mut policy = original.clone();
    let mut last = control.clone();
    let mut effort = HandEffort::default();
    let mut span_s = 0.0;
    let mut demos = 0usize;
    let session = config.session();
    while !last.success() && demos < config.protocol.max_rounds.max(1) {
        let (pol, res) = demonstrate(setup, config, &session, hand, &mut rng, moved)?;
        effort = effort.plus(&session_effort(&res));
        span_s += session_span_s(&res);
        demos += 1;
        safety.add(setup, &format!("redemonstrate/demonstration_{demos}"), &res);
        policy = pol;
        let check = run_at(setup, config, &policy, (Teacher::idle(), Vec::new()), moved)?;
        safety.add(
            setup,
            &format!("redemonstrate/check_{demos}"),
            &check.result,
        );
        last = check.verdict;
    }
    let names: Vec<&str> = (0..demos).map(|_| "demonstrate").collect();
    let outcome = MethodOutcome {
        method: Method::Redemonstrate,
        rounds: demos,
        capped: !last.success(),
        behaviours: names.join(";"),
        effort,
        span_s,
        accepted: last.success(),
        last_failures: failure_names(&last.failures),
        executions: vec![(last.success(), last.error_m)],
    };
    Ok(Taught {
        outcome,
        policy,
        control: control.clone(),
    })
}

/// `protocol.executions` further executions of a method's final policy into its outcome, the
/// box put back by hand within `scene.replace_jitter_m` of the new start each time.
fn execute(
    setup: &PairSetup,
    config: &CorrConfig,
    taught: &mut Taught,
    safety: &mut Safety,
) -> Result<(), TaskError> {
    let moved = moved_start(setup, config);
    let name = taught.outcome.method.name();
    for j in 0..config.protocol.executions {
        let mut rng = stream(config, setup, &format!("execution/{name}/{j}"));
        let at = moved + jitter(&mut rng, config.scene.replace_jitter_m);
        let v = run_at(
            setup,
            config,
            &taught.policy,
            (Teacher::idle(), Vec::new()),
            at,
        )?;
        safety.add(setup, &format!("{name}/execution_{j}"), &v.result);
        let v = v.verdict;
        taught.outcome.executions.push((v.success(), v.error_m));
    }
    Ok(())
}

/// Runs one pair: the demonstration, the negative control, both methods and their executions.
pub fn run_pair(setup: &PairSetup, config: &CorrConfig) -> Result<PairOutcome, TaskError> {
    let abilities = Abilities {
        comfort_force_n: person(config, setup).and_then(|p| p.comfort_force_n),
        ..Abilities::draw(config, setup.teacher)
    };
    let hand = abilities.hand(&config.teacher);
    let mut safety = Safety::default();
    let (original, demo_effort) = first_demonstration(setup, config, hand, &mut safety)?;
    let mut corrected = correct(setup, config, &original, hand, &mut safety)?;
    let control = corrected.control.clone();
    let mut redone = redemonstrate(setup, config, (&original, &control), hand, &mut safety)?;
    execute(setup, config, &mut corrected, &mut safety)?;
    execute(setup, config, &mut redone, &mut safety)?;
    Ok(PairOutcome {
        teacher: setup.teacher,
        waypoints: setup.waypoints,
        safety: safety.0,
        abilities,
        demo_effort,
        control_success: control.success(),
        control_error_m: control.error_m,
        control_failures: failure_names(&control.failures),
        methods: vec![corrected.outcome, redone.outcome],
    })
}

/// The criteria of the box task, from its parts.
pub fn box_criteria(
    target: Vector3<f64>,
    radius_m: f64,
    tilt_deg: f64,
    slip_m: f64,
    sync_s: f64,
) -> Criteria {
    Criteria {
        target,
        radius_m,
        tilt_max_rad: tilt_deg.to_radians(),
        lift_min_m: 0.05,
        slip_max_m: slip_m,
        step_tolerance_s: Some(sync_s),
        arrive_m: 0.01,
    }
}

impl CorrConfig {
    /// How a person judges an execution.
    pub fn criteria(&self) -> Criteria {
        let p = &self.protocol;
        box_criteria(
            self.place_target(),
            p.success_radius_m,
            p.success_tilt_deg,
            p.slip_max_m,
            p.sync_tolerance_s,
        )
    }
}
