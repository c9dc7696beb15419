//! The corrections study's configuration: one typed struct, every field with its unit and
//! source, the defaults the paper's (12 teachers, 0–2 waypoints) or ours where it gives none.

use nalgebra::Vector3;

/// The box's body and its free joint.
pub const BOX_BODY: (&str, &str) = ("box", "box_free");

use crate::execution::SessionParams;
use crate::experiment::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig};
use crate::experiment::study::Plan;
use crate::scene::{Fixture, FreeBox, SceneParams, Target};
use crate::teacher::person::PersonRanges;
use crate::teacher::HandParams;

/// How each execution is run and judged (the `protocol` section).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrProtocol {
    /// Seed of every random draw (each teacher's abilities, each session's teacher).
    pub seed: u64,
    /// Executions of each method's final policy after teaching, besides the teacher's own last
    /// check (the autonomous run at the new start that ended the teaching, which counts as
    /// execution 0), the box put back by hand within `scene.replace_jitter_m` each time (0: the
    /// budget of `simple reproduce`, where each pair already takes six sessions of 10–15 s
    /// simulated; `--set protocol.executions=3` for more).
    pub executions: usize,
    /// Most correction rounds, and most new demonstrations, per pair (5, as the other
    /// studies).
    pub max_rounds: usize,
    /// An execution succeeds when the box ends within this distance of its place on the
    /// crate, m (5 cm, as the other studies).
    pub success_radius_m: f64,
    /// ... tilted less than this from upright, degrees (10°).
    pub success_tilt_deg: f64,
    /// ... and slipped less than this in the grasp, m (1 cm).
    pub slip_max_m: f64,
    /// The plates must arrive at the box within this time of each other, s (0.5).
    pub sync_tolerance_s: f64,
    /// Rate of the logged time series, Hz (nothing per step is written by this study).
    pub log_rate_hz: f64,
}

/// The simulated teachers (the `teachers` section): how many, and the ranges their abilities
/// are drawn from, uniformly, each from its own seeded stream.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeacherPool {
    /// Number of teachers (paper §V-E: 12).
    pub count: usize,
    /// The force limit of their hand, N (20–60 N, issue 18).
    pub force_max_n: [f64; 2],
    /// Their speed as a factor of `teacher.speed_m_per_s` (± 20 %, issue 18).
    pub speed_factor: [f64; 2],
    /// Their hand's size as its grip stiffness, N/m (2000–4000 around the default 3000, our
    /// choice: a smaller hand holds a handle with less skin in contact).
    pub grip_stiffness_n_per_m: [f64; 2],
}

/// The scene (the `scene` section): the box the plates squeeze and the crate it goes on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrScene {
    /// The box's full size, x, y (between the plates), z, m (0.20 × 0.40 × 0.20, our
    /// choice: as wide as the crate of §V-A–B, which the plates' reach needs).
    pub box_size_m: [f64; 3],
    /// Its mass, kg (0.5, our choice: light enough for a 20 N squeeze to hold).
    pub box_mass_kg: f64,
    /// Its sliding friction (1.0).
    pub box_friction: f64,
    /// The box's nominal start: its centre's x, m (y = 0, on the table).
    pub box_x_m: f64,
    /// The crate the box goes on, full size, m (narrower than the box along y, so that the
    /// plates pass beside it).
    pub crate_size_m: [f64; 3],
    /// The crate's centre x, m (y = 0, on the table).
    pub crate_x_m: f64,
    /// Sliding friction of the plates' pads (1.5, as §V-A–B).
    pub pad_friction: f64,
    /// The experimenter puts the box back for each execution within ± this, m (1 cm).
    pub replace_jitter_m: f64,
    /// Scales the arms' joint damping, friction and rotor inertia (1: the Panda's; below 1 an
    /// arm lighter to drag by hand, a control).
    #[serde(default = "one")]
    pub arm_drag_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// The task (the `task` section).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrTask {
    /// The variants: how many waypoints each has (paper §V-E: 0, 1 and 2).
    pub waypoints: Vec<usize>,
    /// The via points, the box centre's x, y at the carrying height, m; a task with k
    /// waypoints uses the first k (our choice: to the side and back, 12 cm off the line).
    pub via_m: Vec<[f64; 2]>,
    /// The offset of the box's start after the first demonstration, x, y, m (−0.10, 0: 10 cm
    /// nearer the robot, along the plates; our choice, the paper gives no size. At 8 cm the
    /// original policy, whose plates meet the box off its centre and let it slide part of the
    /// way back, still put it within 4.8 cm of its place with two waypoints: inside the 5 cm
    /// success radius, so the negative control would not have failed).
    pub offset_m: [f64; 2],
    /// In a demonstration each hand squeezes the box with this force, N, giving along the
    /// squeeze and guiding the plate across it (30 N, our choice: the controller's saturated
    /// pull, paper §V; far above the 1.6 N that keeps the 0.5 kg box from slipping between
    /// pads of friction 1.5, m·g / 2μ, as people grip an unfamiliar load with a wide margin,
    /// Johansson & Westling 1984). The hand's force is then the physics': the squeeze plus
    /// what guiding the arm takes, bounded by the hand's limit.
    pub demo_squeeze_n: f64,
    /// The box is carried this far above its place on the crate, m.
    pub carry_clearance_m: f64,
    /// The teacher steers the plates onto the box when they met it more than this off its
    /// centre in the failed execution, m (2 cm: what a person sees).
    pub align_min_m: f64,
    /// When the grasp failed the teacher presses each plate on with this force, N (bounded by
    /// their hand's limit).
    pub press_force_n: f64,
    /// Ramps in and out of the teacher's steering, s.
    pub ramp_s: f64,
    /// The teacher lets go of the plates they steer once they see the box this far up, m
    /// (0.03: the plates carry it then; a larger value is a teacher who keeps holding on
    /// while the robot carries the box, up to 30 s).
    #[serde(default = "let_go")]
    pub let_go_lift_m: f64,
}

fn let_go() -> f64 {
    0.03
}

/// The study's complete configuration.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrConfig {
    /// Executions, seed, success, rounds.
    pub protocol: CorrProtocol,
    /// Each arm's GGP.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling (on: the plates hold the box together).
    pub controller: ControllerConfig,
    /// How sessions start and end.
    pub execution: ExecutionConfig,
    /// The hand every teacher starts from (their force limit, grip stiffness and speed are
    /// then their own, `teachers`).
    pub teacher: HandParams,
    /// The simulated teachers.
    pub teachers: TeacherPool,
    /// The ranges each teacher's person is drawn from (their eyes and pace, the user
    /// studies' own ranges), or the ideal observer as a control (`people.ideal = true`). A
    /// configuration without this section gets the ranges.
    #[serde(default, deserialize_with = "crate::teacher::person::checked_ranges")]
    pub people: PersonRanges,
    /// The scene.
    pub scene: CorrScene,
    /// The task.
    pub task: CorrTask,
}

/// The study's defaults: 12 teachers × 3 tasks, or 2 × 1 in the quick plan.
pub fn default_config(plan: &Plan) -> CorrConfig {
    let controller = ControllerConfig {
        coupling: true,
        ..ControllerConfig::default()
    };
    CorrConfig {
        protocol: CorrProtocol {
            seed: plan.seed,
            executions: 0,
            max_rounds: 5,
            success_radius_m: crate::experiment::bimanual::SUCCESS_RADIUS_M,
            success_tilt_deg: 10.0,
            slip_max_m: 0.01,
            sync_tolerance_s: 0.5,
            log_rate_hz: plan.log_rate_hz,
        },
        policy: PolicyConfig::default(),
        controller,
        execution: ExecutionConfig::default(),
        teacher: HandParams::default(),
        teachers: TeacherPool {
            count: if plan.quick { 2 } else { 12 },
            force_max_n: [20.0, 60.0],
            speed_factor: [0.8, 1.2],
            grip_stiffness_n_per_m: [2000.0, 4000.0],
        },
        people: PersonRanges::default(),
        scene: CorrScene {
            box_size_m: [0.20, 0.40, 0.20],
            box_mass_kg: 0.5,
            box_friction: 1.0,
            box_x_m: 0.58,
            crate_size_m: [0.20, 0.28, 0.12],
            crate_x_m: 0.22,
            pad_friction: 1.5,
            replace_jitter_m: 0.01,
            arm_drag_scale: 1.0,
        },
        task: CorrTask {
            waypoints: if plan.quick { vec![0] } else { vec![0, 1, 2] },
            via_m: vec![[0.45, 0.12], [0.33, -0.12]],
            offset_m: [-0.10, 0.0],
            demo_squeeze_n: 30.0,
            carry_clearance_m: 0.06,
            align_min_m: 0.02,
            press_force_n: 40.0,
            ramp_s: 0.5,
            let_go_lift_m: 0.03,
        },
    }
}

impl CorrConfig {
    /// The scene: the box on the table at its nominal start, the crate, the place marker.
    pub fn scene_params(&self) -> SceneParams {
        let s = &self.scene;
        let b = s.box_size_m;
        let c = s.crate_size_m;
        let place = self.place_target();
        SceneParams {
            name: "user_corrections".to_owned(),
            objects: vec![FreeBox {
                name: BOX_BODY.0.to_owned(),
                size: b,
                mass: s.box_mass_kg,
                pos: [s.box_x_m, 0.0, b[2] / 2.0],
                friction: s.box_friction,
                rgba: [0.8, 0.55, 0.25, 1.0],
            }],
            fixtures: vec![Fixture {
                name: "crate".to_owned(),
                size: c,
                pos: [s.crate_x_m, 0.0, c[2] / 2.0],
            }],
            targets: vec![Target {
                name: "box_place".to_owned(),
                pos: place.into(),
                half_size: [b[0] / 2.0, b[1] / 2.0, 0.002],
            }],
            pad_friction: s.pad_friction,
            arm_drag_scale: s.arm_drag_scale,
            ..SceneParams::dual_panda()
        }
    }

    /// Where the box's centre should end: standing on the crate's middle, world, m.
    pub fn place_target(&self) -> Vector3<f64> {
        let s = &self.scene;
        Vector3::new(s.crate_x_m, 0.0, s.crate_size_m[2] + s.box_size_m[2] / 2.0)
    }

    /// The box's nominal start, world, m.
    pub fn nominal_start(&self) -> Vector3<f64> {
        Vector3::new(self.scene.box_x_m, 0.0, self.scene.box_size_m[2] / 2.0)
    }

    /// The session parameters, following the box.
    pub fn session(&self) -> SessionParams {
        config::session_params(
            &self.policy,
            &self.controller,
            &self.execution,
            self.protocol.log_rate_hz,
            Some(BOX_BODY.0),
        )
    }

    /// The pairs, in unit order: teacher-major, then the tasks.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        (0..self.teachers.count)
            .flat_map(|t| self.task.waypoints.iter().map(move |&w| (t, w)))
            .collect()
    }
}
