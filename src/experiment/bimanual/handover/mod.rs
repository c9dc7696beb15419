//! Object hand-over (paper §V-C, Fig. 9): the right arm picks the box and places it on the
//! centre line; the left arm picks it there and places it in front of itself. Each arm is
//! demonstrated alone, with the gripper. Executed together uncorrected (the negative control)
//! the left arm reaches the centre line before the box. When an execution fails, the teacher
//! holds the left arm at its start until they see the box put down on the centre line and the
//! right hand clear of it ([`HoldUntilPlaced`]); the recording of both arms (the left one now
//! waits) replaces the policy. Then the task is executed several times in one session,
//! autonomously: whenever the robot has come to rest, the experimenter puts the box back by hand
//! where it stood when the right arm was taught (± 5 mm, ± 3° about z: `scene.replace_*`) and
//! the teacher drags both arms back to where they started (the
//! stiffness drops while they are dragged away from the demonstration; the time belief
//! re-localises).

use nalgebra::{UnitQuaternion, Vector3};

mod params;
mod repeat;

pub use params::{
    default_config, HandoverConfig, HandoverParams, HandoverTask, BOX_BODY, PAPER_ERROR_M,
};

use repeat::Repeat;

use super::objects::{jitter, place_free_body};
use super::outcome::RunKind;
use super::outcome::{ExecutionRecord, TrialOutcome, TrialRecord};
use super::rounds::{attempt, correct_until_success, Replays, RunAt};
use super::scaffold::DualArmTask;
use super::teaching::{teach, teacher, Stroke};
use super::{BoxScene, Presentation, PutBackAround, TaskError};
use crate::execution::Session;
use crate::experiment::study::{Plan, StudyError};
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::rng::Rng;
use crate::robot::{panda, Side};
use crate::scene::SceneParams;
use crate::teacher::{Correction, Criteria, Failure, HoldUntilPlaced, Teacher, Waypoint};

/// The gripper pointing down with its fingers closing along y (across the box's faces).
pub fn grasp_orientation() -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
}

/// The hand's height (its TCP, between the fingertips) when grasping on the table, m: the
/// pads reach 4 mm beyond the TCP, so their lower ends are 3 mm above the table and they
/// hold the box by its lower part.
pub const GRASP_Z: f64 = 0.007;

/// The pick-and-place strokes: open, above `from`, wait, down, wait, close, up, above `to`,
/// wait, down, wait, open, up, and the rest pose `rest`.
pub fn pick_place_strokes(
    from: Vector3<f64>,
    to: Vector3<f64>,
    rest: Vector3<f64>,
    carry_z: f64,
) -> Vec<Stroke> {
    let rot = Some(grasp_orientation());
    let at = |p: Vector3<f64>| Stroke::Move(Waypoint { pos: p, rot });
    let open = panda::GRIPPER_MAX_OPENING;
    let above = |p: Vector3<f64>| Vector3::new(p.x, p.y, carry_z);
    vec![
        Stroke::Gripper {
            width: open,
            dwell_s: 0.3,
        },
        at(above(from)),
        // A person lines the hand up above the box before lowering it.
        Stroke::Dwell(0.6),
        at(Vector3::new(from.x, from.y, GRASP_Z)),
        // A person settles the hand around the box before pressing the button.
        Stroke::Dwell(0.6),
        Stroke::Gripper {
            width: 0.0,
            dwell_s: 0.9,
        },
        at(above(from)),
        at(above(to)),
        Stroke::Dwell(0.6),
        at(Vector3::new(to.x, to.y, GRASP_Z + 0.003)),
        Stroke::Dwell(0.6),
        Stroke::Gripper {
            width: open,
            dwell_s: 0.6,
        },
        at(above(to)),
        at(rest),
    ]
}

/// The poses of the scene: box start, centre-line hand-over, final place (world, m).
pub struct Spots {
    /// The box's centre at the start, m.
    pub start: Vector3<f64>,
    /// The `box_handover` marker on the centre line, m.
    pub handover: Vector3<f64>,
    /// The `box_place` marker in front of the left arm, m.
    pub place: Vector3<f64>,
}

/// The hand-over spots of `model`: where the box starts, the centre-line marker and the place marker.
pub fn spots(model: &Model) -> Result<Spots, TaskError> {
    let body = model.body(BOX_BODY.0)?;
    let start = Vector3::from(model.body_pos(body));
    let mut data = crate::mujoco::Data::new(model)?;
    data.forward()?;
    let site = |n: &str| -> Result<Vector3<f64>, TaskError> {
        Ok(Vector3::from(data.site_pos(model.site(n)?)))
    };
    Ok(Spots {
        start,
        handover: site("box_handover")?,
        place: site("box_place")?,
    })
}

/// Where the arms start, world frame, m: in front of their bases, 0.3 m above the table.
pub fn ready(side: Side) -> Vector3<f64> {
    let y = side.y_sign() * (crate::scene::HANDOVER_ARM_SEPARATION / 2.0 - 0.2);
    Vector3::new(0.35, y, 0.3)
}

/// Where each arm rests at the end of its demonstration: back from where it worked and
/// clear of its own start, so that the last stretch of its path (from where it put the box
/// down up to here) passes more than 2 λ_x = 0.1 m from its start and from the space above it
/// (`tests/bimanual.rs` measures it on the taught paths). Dragged down onto its start from
/// above, an arm is then closest to the start of its path while still further than λ_x from
/// every node: σ is above its threshold there and the time belief jumps to the start (with
/// the authors' GGP it otherwise walks back one sample per step, and nearer than 2 λ_x to the
/// nodes it was at, the time term keeps it there). The right arm put the box on the centre
/// line and retreats back towards it; the left arm put it down in front of itself and
/// retreats back and outwards. (It was ready + (−0.1, ±0.1, 0.1), from which the last stretch
/// passes 5 cm from the start.)
pub fn rest(side: Side) -> Vector3<f64> {
    let sy = side.y_sign();
    match side {
        Side::Right => Vector3::new(0.15, sy * 0.15, 0.35),
        Side::Left => Vector3::new(0.2, sy * 0.5, 0.35),
    }
}

/// One trial: the two demonstrations, the correction round and the executions.
pub fn run_trial(
    model: &Model,
    config: &HandoverConfig,
    trial: usize,
) -> Result<TrialOutcome, TaskError> {
    let (p, size) = (&HandoverParams::of(config), &config.protocol);
    let mut rng = Rng::for_unit(size.seed, "handover", trial as u64);
    let (person, _) = config.person("handover", trial);
    let person = person.as_ref();
    let session = p.session.clone();
    let spots = spots(model)?;
    let offset = jitter(&mut rng, p.object_jitter_m);
    let start = spots.start + offset;
    let mut out = TrialOutcome::new(trial);
    out.keep_all_runs = size.keep_every_run;
    let scene = config.scene.scene().name;
    let home = Side::BOTH.map(|s| Some((ready(s), grasp_orientation())));

    // The right arm: from the start to the centre line.
    let right_strokes = pick_place_strokes(start, spots.handover, rest(Side::Right), p.carry_z);
    let t = teacher(&mut rng, p.hand, 1.0, person);
    let (rec_r, res) = teach(
        model,
        &p.taught,
        t,
        home,
        [None, Some(&right_strokes)],
        |s| Ok(place_free_body(s, BOX_BODY.1, start)?),
    )?;
    out.series("demo_right", &res.log);
    out.safety("demo_right", &res);
    out.keep("demo_right", RunKind::Demonstration, &scene, &res, None);
    out.recording("demo_right", &rec_r);
    // The left arm: the box put on the centre line for it.
    let left_strokes = pick_place_strokes(spots.handover, spots.place, rest(Side::Left), p.carry_z);
    let t = teacher(&mut rng, p.hand, 1.0, person);
    let (rec_l, res) = teach(
        model,
        &p.taught,
        t,
        home,
        [Some(&left_strokes), None],
        |s| Ok(place_free_body(s, BOX_BODY.1, spots.handover)?),
    )?;
    out.series("demo_left", &res.log);
    out.safety("demo_left", &res);
    out.keep("demo_left", RunKind::Demonstration, &scene, &res, None);
    out.recording("demo_left", &rec_l);
    let get = |rec: &crate::policy::Recording, side| {
        rec.arm(side).cloned().ok_or(TaskError::MissingArm { side })
    };
    let policy = [get(&rec_l, Side::Left)?, get(&rec_r, Side::Right)?];

    // Executed together: the negative control; then a correction round per failed execution.
    let criteria = Criteria {
        target: Vector3::new(spots.place.x, spots.place.y, spots.start.z),
        radius_m: size.success_radius_m,
        tilt_max_rad: size.success_tilt_deg.to_radians(),
        lift_min_m: 0.5 * (p.carry_z - GRASP_Z),
        slip_max_m: size.slip_max_m,
        step_tolerance_s: None,
        arrive_m: 0.01,
    };
    // Every run of the rounds with the box where it stood when the right arm was taught (the
    // executions' put-backs are the repetitions' own, `repeat`).
    let run = |pol: &[ArmDemo; 2], t: Teacher, c: Vec<Box<dyn Correction>>, _: RunAt| {
        let params = if c.is_empty() { &session } else { &p.taught };
        attempt(model, params, pol, t, c, (start, 0.0), criteria)
    };
    let rounds = correct_until_success(
        size.max_rounds,
        policy,
        &mut out,
        Replays {
            scene: &scene,
            uncorrected: "uncorrected, the arms taught separately",
        },
        run,
        || teacher(&mut rng, p.hand, 1.0, person),
        |last| {
            let mut behaviours: Vec<Box<dyn Correction>> = Vec::new();
            if last.failed(Failure::OffTarget) {
                behaviours.push(Box::new(HoldUntilPlaced::new(0, spots.handover)));
            }
            behaviours
        },
    )?;
    let reference = rounds
        .reference
        .as_ref()
        .unwrap_or(&rounds.control)
        .final_pos;

    // Executions, repeated in one session by dragging the arms back.
    let mut session_exec = Session::new(
        model,
        &Side::BOTH,
        rounds.policy.iter().cloned().map(Some).collect(),
        Teacher::new(p.hand, Vec::new(), &mut rng),
        session.clone(),
    )?;
    let mut put_back = Rng::for_unit(size.seed, "handover/put_back", trial as u64);
    // Put back by hand around where the box stood when the right arm was taught (or, the
    // control, around the nominal spot).
    let (spot, spot_offset) = match p.replace_around {
        PutBackAround::Taught => (start, offset),
        PutBackAround::Nominal => (spots.start, Vector3::zeros()),
    };
    let first = repeat::put_down(&mut put_back, p);
    session_exec.place_object(spot + first.0, first.1)?;
    let mut state = Repeat::new(criteria, size.executions, p, spot, first);
    let result = session_exec
        .run_with(|obs, teacher, world| state.step(obs, teacher, world, &mut put_back))?;
    out.series("executions", &result.log);
    out.safety("executions", &result);
    let t0 = result.start_time;
    // Trial 0's replay of execution 0: the session up to the end of its first window.
    if let Some(&(_, end)) = state.windows.first() {
        out.replay_until(
            "execution_0",
            "final policy, execution 0",
            &scene,
            &result,
            end + t0,
        );
    }
    for (j, (a, b)) in state.windows.iter().enumerate() {
        let (a, b) = (a + t0, b + t0);
        let part: Vec<_> = result
            .log
            .iter()
            .filter(|r| r.t_s >= a - 1e-9 && r.t_s < b - 1e-9)
            .copied()
            .collect();
        out.execution_log(j, &part, size.time_series);
        let (name, verdict) = (format!("execution_{j}"), state.verdicts.get(j));
        out.keep_part(&name, RunKind::Execution, &scene, &result, verdict, (a, b));
    }
    for (j, v) in state.verdicts.iter().enumerate() {
        let mut record = ExecutionRecord::new(
            (trial, j),
            // From the nominal spot: the put-back's spot's offset plus the put-back's.
            (spot_offset + state.offsets[j].0, state.offsets[j].1),
            v,
            reference.into(),
            (criteria.radius_m, criteria.tilt_max_rad),
        );
        // One session runs every execution, so the judge's clock is the session's: the
        // execution's own duration is its window's (from the start it was dragged back to).
        if let Some(&(a, b)) = state.windows.get(j) {
            record.duration_s = b - a;
        }
        out.executions.push(record);
    }
    let (beta_min, belief_jump) = repeat::drag_effects(&result, &state.drags);
    out.trial = TrialRecord {
        drag_beta_min: beta_min,
        drag_belief_jump_s: belief_jump,
        ..TrialRecord::of_rounds(trial, offset, &rounds)
    };
    out.person = person.copied();
    Ok(out)
}

/// The study's one-line description (its binary's `--help`).
pub const ABOUT: &str = "Object hand-over (paper §V-C, Fig. 9): each arm demonstrated alone with the gripper, the uncorrected execution (the negative control), the left arm held until the box is on the centre line while executions fail, and autonomous repetitions by dragging the arms back to the start.";

/// How the study is presented.
const PRESENTATION: Presentation = Presentation {
    name: "handover",
    figure_title: "hand-over (Fig. 9)",
    // Fig. 9: the repeated executions with the drags back to the start.
    figure_solid: "executions",
    paper_ref: "§V-C, Fig. 9",
    paper_error_m: PAPER_ERROR_M,
    paper_note: "one correction: the left arm held until the box is on the centre line (§V-C)",
    paper_rounds: &[(1, 5)],
};

/// The study: one unit per trial.
pub struct Handover;

impl DualArmTask for Handover {
    type Task = HandoverTask;
    type Scene = BoxScene;
    /// The hand-over scene.
    type Context = Model;

    fn presentation(&self) -> &'static Presentation {
        &PRESENTATION
    }

    fn config(&self, plan: &Plan) -> HandoverConfig {
        default_config(plan)
    }

    fn scenes(&self, config: &HandoverConfig) -> Vec<SceneParams> {
        vec![config.scene.scene()]
    }

    fn prepare(&self, config: &HandoverConfig) -> Result<Model, StudyError> {
        let model = super::compile(config.scene.scene())?;
        config.video.check_camera(&model)?;
        Ok(model)
    }

    fn run_trial(
        &self,
        model: &Model,
        config: &HandoverConfig,
        trial: usize,
    ) -> Result<TrialOutcome, TaskError> {
        run_trial(model, config, trial)
    }

    fn finding(&self, outcomes: &[TrialOutcome]) -> String {
        let b = outcomes
            .iter()
            .filter_map(|o| o.trial.drag_beta_min)
            .fold(f64::INFINITY, f64::min);
        format!("; stiffness fell to β = {b:.2} while dragged back")
    }
}
