//! The task of §V-D: pick a box with both arms (pressed between the two plates, as in the
//! crate experiments) and stack it on another box. The scene, the intent both teaching methods
//! share (one list of sub-goals per arm), one teaching attempt by either method (the same
//! person, session clock, safety reflex and judge; only the input differs), and how a person
//! judges an attempt and an execution.

use nalgebra::Vector3;

use crate::execution::input::{operate, Input, OperateEnd};
use crate::execution::{Flow, Session, SessionParams};
use crate::experiment::bimanual::crate_async::{crate_center, crate_home};
use crate::experiment::bimanual::crate_task::{plate_facing, CRATE_BODY};
use crate::experiment::bimanual::objects::place_free_body;
use crate::experiment::bimanual::TaskError;
use crate::mujoco::Model;
use crate::policy::Recording;
use crate::robot::Side;
use crate::scene::{CrateSpec, Fixture, SceneParams, Target, CRATE_PLACE_X};
use crate::teacher::operator::{Operator, SubGoal};
use crate::teacher::{Criteria, HandParams, Observation, TaskJudge, Teacher, Verdict};

/// The scene: the box to pick (the crate of §V-A/B) on the table, and the box to stack it on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StackScene {
    /// The box the arms pick.
    #[serde(rename = "box")]
    pub box_spec: CrateSpec,
    /// The box it is stacked on (fixed to the table), full size x, y, z, m (0.24 × 0.28 ×
    /// 0.12, our choice: narrower than the picked box between the plates, so that the plates
    /// pass beside it).
    pub base_size_m: [f64; 3],
    /// Sliding friction of the plates' pads (1.5, as the crate scenes).
    pub pad_friction: f64,
    /// Time constant of the foam's contact, s (0.2, as the crate scenes).
    pub foam_time_constant_s: f64,
    /// The box is put down within ± this of its spot on x and y, m (1 cm).
    pub start_jitter_m: f64,
    /// Scales the arms' joint damping, friction and rotor inertia (1: the Panda's; more: an
    /// arm heavier to drag in teaching mode, a control).
    #[serde(default = "one")]
    pub arm_drag_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for StackScene {
    fn default() -> StackScene {
        let d = SceneParams::dual_panda();
        StackScene {
            box_spec: CrateSpec::default(),
            base_size_m: [0.24, 0.28, 0.12],
            pad_friction: d.pad_friction,
            foam_time_constant_s: d.foam_solref[0],
            start_jitter_m: 0.01,
            arm_drag_scale: 1.0,
        }
    }
}

impl StackScene {
    /// The scene, with contacts between the robot's bodies (so that a self-collision is seen).
    pub fn scene(&self) -> SceneParams {
        let mut p = SceneParams::crate_scene_with(&self.box_spec);
        p.name = "teleop_stack".to_owned();
        let b = self.base_size_m;
        p.fixtures = vec![Fixture {
            name: "base_box".to_owned(),
            size: b,
            pos: [CRATE_PLACE_X, 0.0, b[2] / 2.0],
        }];
        let s = self.box_spec.size;
        p.targets = vec![Target {
            name: "stack_place".to_owned(),
            pos: [CRATE_PLACE_X, 0.0, b[2] + s[2] / 2.0],
            half_size: [s[0] / 2.0, s[1] / 2.0, 0.002],
        }];
        p.pad_friction = self.pad_friction;
        p.foam_solref[0] = self.foam_time_constant_s;
        p.arm_contacts = true;
        p.arm_drag_scale = self.arm_drag_scale;
        p
    }

    /// Where the picked box should end: on the base box, world frame, m.
    pub fn target(&self) -> Vector3<f64> {
        Vector3::new(
            CRATE_PLACE_X,
            0.0,
            self.base_size_m[2] + self.box_spec.size[2] / 2.0,
        )
    }
}

/// How the arms take and carry the box (the `task.plan` section).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanParams {
    /// The hands aim this far inside the box's faces when they press it, m (0.05: as deep as
    /// the attractor's saturation, so that the mice squeeze with the controller's 30 N, and a
    /// hand on a plate, whose grip gives less, with its force limit).
    pub squeeze_m: f64,
    /// The box is carried this far above the base box's top, m (bottom face; our choice).
    pub clearance_m: f64,
    /// The person wants to see a hand on the box this long before they call it pressed, s.
    pub press_hold_s: f64,
}

impl Default for PlanParams {
    fn default() -> PlanParams {
        PlanParams {
            squeeze_m: 0.05,
            clearance_m: 0.06,
            press_hold_s: 0.6,
        }
    }
}

/// The intent of one arm: the sub-goals of the pick and stack around a box centred at `c`, of
/// width `width` between the plates, stacked at `place` (its centre there).
pub fn plan(side: Side, c: Vector3<f64>, scene: &StackScene, p: &PlanParams) -> Vec<SubGoal> {
    let sy = side.y_sign();
    let half = scene.box_spec.size[1] / 2.0;
    let rot = plate_facing(side);
    let place = scene.target();
    let lift = scene.base_size_m[2] + p.clearance_m;
    let at = |x: f64, y0: f64, gap: f64, z: f64| Vector3::new(x, y0 + sy * (half + gap), z);
    let inward = Vector3::new(0.0, -sy, 0.0);
    let reach = |pos| SubGoal::Reach { pos, rot };
    let carry = |object| SubGoal::Carry {
        object,
        rot,
        axis: inward,
        press_m: p.squeeze_m,
    };
    let (px, py) = (place.x, place.y);
    vec![
        reach(at(c.x, c.y, 0.12, c.z + lift)),
        reach(at(c.x, c.y, 0.06, c.z)),
        SubGoal::Press {
            pos: at(c.x, c.y, -p.squeeze_m, c.z),
            rot,
            hold_s: p.press_hold_s,
        },
        carry(Vector3::new(c.x, c.y, c.z + lift)),
        carry(Vector3::new(px, py, place.z + 0.02)),
        carry(Vector3::new(px, py, place.z + 0.005)),
        reach(at(px, py, 0.10, place.z)),
        reach(at(px + 0.10, py, 0.20, place.z + 0.2)),
    ]
}

/// How a person judges the task: the box lifted over the base box, not dropped, not slipping,
/// put down on the base box upright within the success radius (no requirement on when the
/// hands arrive: the result counts).
pub fn criteria(scene: &StackScene, radius_m: f64, tilt_max_rad: f64, slip_max_m: f64) -> Criteria {
    Criteria {
        target: scene.target(),
        radius_m,
        tilt_max_rad,
        lift_min_m: scene.base_size_m[2],
        slip_max_m,
        step_tolerance_s: None,
        arrive_m: 0.01,
    }
}

/// Why a teaching attempt failed, as the person sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// The robot's reflex stopped it: two of its bodies touched.
    SelfCollision,
    /// The robot's reflex stopped it: a joint at its limit.
    JointLimit,
    /// The box fell, or turned out of the grasp.
    BoxDropped,
    /// The operator finished but the box is not on the other box (off it, tilted, slipped).
    NotStacked,
    /// The attempt's time ran out before the operator was done.
    Timeout,
}

impl Cause {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Cause::SelfCollision => "self_collision",
            Cause::JointLimit => "joint_limit",
            Cause::BoxDropped => "box_dropped",
            Cause::NotStacked => "not_stacked",
            Cause::Timeout => "timeout",
        }
    }
}

/// One teaching attempt: its recording (both arms, from the start of the demonstration to its
/// end), how long it took, and what failed (None: the box is on the other box).
pub struct Taught {
    /// The demonstration.
    pub recording: Recording,
    /// Sim time from the start of the demonstration to its end (or to the failure), s.
    pub duration_s: f64,
    /// What failed.
    pub failure: Option<Cause>,
    /// The person's judgement of the attempt.
    pub verdict: Verdict,
    /// The aimed movements the person made (first movements and corrections).
    pub movements: usize,
    /// What the person's hands did on the arms (kinesthetic teaching; zero with the mice).
    pub effort: crate::execution::HandEffort,
    /// The session's safety peaks per arm.
    pub safety: Vec<(Side, crate::execution::SafetyPeaks)>,
}

/// Tilt beyond which a person sees the box turning out of the grasp, rad (45°, our choice).
const TURNED_OUT_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// Whether a person sees the box falling: lifted, no hand on it and going down fast, or turned
/// far out of upright.
pub fn box_falling(obs: &Observation, start_z: f64) -> bool {
    let Some(o) = obs.object else { return false };
    let held = obs.touching.iter().any(|&t| t);
    let lifted = o.pos.z - start_z > 0.02;
    (lifted && !held && o.vel.z < -0.3) || o.tilt() > TURNED_OUT_RAD
}

/// The scene for one attempt: the arms at home beside the box, the box put at `c`.
fn setup<'m>(
    model: &'m Model,
    params: &SessionParams,
    c: Vector3<f64>,
    teacher: Teacher,
) -> Result<Session<'m>, TaskError> {
    let nominal = crate_center(model)?;
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![None, None],
        teacher,
        params.clone(),
    )?;
    let home = Side::BOTH.map(|s| Some(crate_home(s, nominal)));
    session.move_to(&home)?;
    place_free_body(&mut session, CRATE_BODY.1, c)?;
    Ok(session)
}

/// One teaching attempt: `operator` drives both arms through `input` (the mice, or their
/// hands on the plates) with the box at `c`, for at most `limit_s`, judged by `criteria`; the
/// robot's reflex watches joints within `joint_margin_rad` of their limits and the arms'
/// bodies, whichever the input. Teaching time is the session's clock from the start (the
/// person takes hold of the mice or the plates) to when they see the last step done.
pub fn attempt(
    model: &Model,
    params: &SessionParams,
    (mut operator, input, hand): (Operator, Input, HandParams),
    (c, criteria): (Vector3<f64>, Criteria),
    limit_s: f64,
    joint_margin_rad: f64,
) -> Result<Taught, TaskError> {
    let mut params = params.clone();
    // The session's own time limit (ten times its extra time without a policy) above ours.
    params.extra_time_s = params.extra_time_s.max(limit_s);
    let mut person = Teacher::idle();
    person.hand = hand;
    let mut session = setup(model, &params, c, person)?;
    session.watch_safety(joint_margin_rad);
    let mut judge = TaskJudge::new(criteria, 2);
    let (result, end) = operate(&mut session, &mut operator, input, limit_s, |obs| {
        judge.observe(obs);
        box_falling(obs, c.z)
    })?;
    let verdict = judge.verdict();
    let (duration_s, failure) = match end {
        OperateEnd::Finished(t) => (t, (!verdict.success()).then_some(Cause::NotStacked)),
        OperateEnd::Reflex(r, t) => (
            t,
            Some(match r {
                crate::teacher::Reflex::SelfCollision => Cause::SelfCollision,
                crate::teacher::Reflex::JointLimit => Cause::JointLimit,
            }),
        ),
        OperateEnd::Stopped(t) => (t, Some(Cause::BoxDropped)),
        OperateEnd::TimedOut => (result.duration, Some(Cause::Timeout)),
    };
    let recording = Recording {
        arms: result
            .recording
            .arms
            .iter()
            .map(|(s, d)| (*s, d.window(0.0, duration_s)))
            .collect(),
    };
    let effort = result
        .effort
        .iter()
        .fold(crate::execution::HandEffort::default(), |a, e| a.plus(e));
    Ok(Taught {
        recording,
        duration_s,
        failure,
        verdict,
        movements: operator.movements(),
        effort,
        safety: result.safety,
    })
}

/// One execution of a learned `policy` (left, right), the box put at `c`, judged by
/// `criteria`; the person stops watching when they see the box fall (the verdict says so), or
/// when the robot has stood still for [`REST_S`](crate::experiment::bimanual::rounds::REST_S).
pub fn execute(
    model: &Model,
    params: &SessionParams,
    policy: &[crate::policy::ArmDemo; 2],
    (c, criteria): (Vector3<f64>, Criteria),
) -> Result<(Verdict, Vec<(Side, crate::execution::SafetyPeaks)>), TaskError> {
    let [l, r] = policy.clone();
    let mut session = Session::new(
        model,
        &Side::BOTH,
        vec![Some(l), Some(r)],
        Teacher::idle(),
        params.clone(),
    )?;
    session.place_object(c, 0.0)?;
    let mut judge = TaskJudge::new(criteria, 2);
    let mut rest_since: Option<f64> = None;
    let result = session.run_with(|obs, _, _| {
        judge.observe(obs);
        let t = obs.t_s;
        rest_since = if obs.hands_at_rest(0.005) {
            Some(rest_since.unwrap_or(t))
        } else {
            None
        };
        let rested =
            rest_since.is_some_and(|s| t - s >= crate::experiment::bimanual::rounds::REST_S);
        if box_falling(obs, c.z) || rested {
            Flow::Stop
        } else {
            Flow::Default
        }
    })?;
    Ok((judge.verdict(), result.safety))
}
