//! What a scene is generated from: [`SceneParams`] (arm separation, table, end-effector,
//! objects, fixtures, targets, time step), the committed scenes' presets, and the task
//! objects' published or chosen dimensions.

use crate::robot::Side;

/// What is mounted on the flange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndEffector {
    /// Nothing: the bare flange (for checks against the published link dynamics).
    None,
    /// The flat plate of the crate experiments (the TU Delft setup's, see
    /// [`crate::robot::panda`]), with a high-friction pad.
    Plate,
    /// A parallel gripper like the Franka Hand, one actuator for the opening width.
    Gripper,
}

/// A free box in the scene (the crate or the hand-over box).
#[derive(Debug, Clone, PartialEq)]
pub struct FreeBox {
    /// Body name; its free joint, geom and centre site are `<name>_free`, `_geom`, `_center`.
    pub name: String,
    /// Full size along x, y, z, m.
    pub size: [f64; 3],
    /// Mass, kg.
    pub mass: f64,
    /// Initial position of its centre, world frame, m.
    pub pos: [f64; 3],
    /// Sliding friction coefficient.
    pub friction: f64,
    /// Colour, red, green, blue, alpha in [0, 1].
    pub rgba: [f64; 4],
}

/// A fixed box in the scene (a raised support, a wall).
#[derive(Debug, Clone, PartialEq)]
pub struct Fixture {
    /// Geom name.
    pub name: String,
    /// Full size, m.
    pub size: [f64; 3],
    /// Centre, world frame, m.
    pub pos: [f64; 3],
}

/// A named target pose, drawn as a translucent marker that collides with nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Site name.
    pub name: String,
    /// World frame, m.
    pub pos: [f64; 3],
    /// Half-sizes of the marker box, m.
    pub half_size: [f64; 3],
}

/// Everything a scene is generated from.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneParams {
    /// Model name, also the file stem under `models/`.
    pub name: String,
    /// Distance between the two arm bases along y, m. The crate squeeze needs 1.2–1.3 m: the
    /// recorded plates reach |y| ≈ 0.42–0.48 m in each arm's frame (the authors' SIMPLe crate recordings), so the gap
    /// between them is the separation minus about 0.85–0.9 m.
    pub arm_separation: f64,
    /// What both arms carry on the flange.
    pub end_effector: EndEffector,
    /// Height of the table top above the floor, m. The world origin is on the table top,
    /// midway between the arm bases.
    pub table_height: f64,
    /// Table top extent along x (from its back edge to its front edge), m.
    pub table_x: [f64; 2],
    /// Table width along y, m.
    pub table_width: f64,
    /// Free bodies: what the arms manipulate.
    pub objects: Vec<FreeBox>,
    /// Fixed boxes besides the table.
    pub fixtures: Vec<Fixture>,
    /// Place poses, markers only.
    pub targets: Vec<Target>,
    /// Sliding friction of the plates' pads and foam (1.5: a high-grip foam, our choice).
    pub pad_friction: f64,
    /// The plates' foam contact softness, MuJoCo solref: time constant, s, and damping ratio.
    /// [0.2, 1.0] was measured with a 50 N squeeze on the crate (`tests/crate_grasp.rs`): see
    /// the test for the compression it gives.
    pub foam_solref: [f64; 2],
    /// Whether the arms' bodies collide with each other (and an arm with its non-adjacent
    /// links): false in the committed scenes (the real robot guards against self-collision in
    /// firmware, so the model spends no contacts on it); true where a study watches for
    /// self-collisions as the firmware does (user_teleop).
    pub arm_contacts: bool,
    /// Scales every arm joint's viscous damping, Coulomb friction and reflected rotor inertia
    /// (1: the Panda's, [`crate::robot::panda`]): above 1 an arm that is harder to drag by
    /// hand in teaching mode, a control of the user studies.
    pub arm_drag_scale: f64,
    /// Simulation step, s: the 1 kHz rate of the Panda's torque interface (libfranka's
    /// `kDeltaT`, 1 ms).
    pub timestep: f64,
    /// MuJoCo's noslip post-solver iterations (`<option noslip_iterations>`, in MuJoCo 2.2.2):
    /// 0 leaves the soft contacts' friction as the main solver gives it, under which an object
    /// held between the soft foam pads creeps down at about 1 mm/s whatever the squeeze (a
    /// soft constraint lets its friction force lag a little behind sticking); the noslip
    /// pass removes that slip in the friction directions. Written only when non-zero.
    pub noslip_iterations: u32,
}

/// MuJoCo's noslip iterations of the scenes with a held object (crate, crate_high,
/// handover): 5, the least that brought the creep of a crate squeezed between two soft foam
/// pads to zero (issue 22; `tests/crate_grasp.rs` holds it lifted for 10 s).
pub const NOSLIP_ITERATIONS: u32 = 5;

/// The default arm separation, m: the middle of the 1.2–1.3 m range the crate squeeze needs.
pub const DEFAULT_ARM_SEPARATION: f64 = 1.25;

/// The bottle crate: a European beverage crate footprint of 0.40 × 0.30 m, 0.28 m tall, 1.5 kg
/// (the footprint of the standard European crate, e.g. de.wikipedia "Getränkekiste"; height and
/// mass are not published, so a choice within a typical 0.27–0.32 m, 1.5–2.5 kg:
/// the light end, since the plates hold it by friction alone).
/// Its long side lies along y, between the plates.
pub const CRATE_SIZE: [f64; 3] = [0.30, 0.40, 0.28];
/// Mass of the bottle crate, kg: see [`CRATE_SIZE`].
pub const CRATE_MASS: f64 = 1.5;
/// Where the crate is picked (x forward of the bases) and placed, m. The recorded picks are
/// at x ≈ 0.55 m (the authors' SIMPLe crate recordings).
pub const CRATE_PICK_X: f64 = 0.55;
/// Where the crate is placed, x forward of the bases, m: our choice, 30 cm nearer the bases
/// than the pick.
pub const CRATE_PLACE_X: f64 = 0.25;
/// Footprint of the raised support in `crate_high` along x and y, m: narrower than the crate,
/// so that the plates reach its sides and the crate placed at `CRATE_PLACE_X` lands clear of
/// the support even when it tilts in the grasp (its near edge is 9 cm beyond the placed crate).
pub const CRATE_SUPPORT_SIZE: [f64; 2] = [0.12, 0.28];
/// Height of the raised support in `crate_high`, m: 0.20 (our choice; it was 0.12, on which
/// the original policy's plates, 14 cm pads centred 14 cm above the table, still overlapped
/// the crate by 9 cm and lifted it: the negative control succeeded, so the study showed
/// nothing. At 0.20 they overlap it by 1 cm).
pub const CRATE_SUPPORT_HEIGHT: f64 = 0.25;

/// The hand-over scene uses a narrower base separation than the crate scenes, so that both
/// grippers reach the centre line comfortably: 1.0 m, as franka_ros' dual-arm example.
pub const HANDOVER_ARM_SEPARATION: f64 = 1.0;
/// The hand-over box: a 3 cm cube, 0.1 kg, leaving 2.5 cm on either side within the
/// gripper's 8 cm opening: room for the placing error of one arm plus the static error of the
/// other (each about 1 cm at 600 N/m against the joints' friction).
pub const HANDOVER_BOX_SIZE: f64 = 0.03;

impl SceneParams {
    /// Arms and table only.
    pub fn dual_panda() -> SceneParams {
        SceneParams {
            name: "dual_panda".to_owned(),
            arm_separation: DEFAULT_ARM_SEPARATION,
            end_effector: EndEffector::Plate,
            table_height: 0.8,
            table_x: [-0.3, 1.0],
            table_width: 2.4,
            objects: Vec::new(),
            fixtures: Vec::new(),
            targets: Vec::new(),
            pad_friction: 1.5,
            foam_solref: [0.2, 1.0],
            arm_contacts: false,
            arm_drag_scale: 1.0,
            timestep: 0.001,
            noslip_iterations: 0,
        }
    }

    /// Crate picking (paper §V-A and §V-B): the crate on the table between the plates.
    pub fn crate_scene() -> SceneParams {
        SceneParams::crate_scene_with(&CrateSpec::default())
    }

    /// [`SceneParams::crate_scene`] with another crate.
    pub fn crate_scene_with(c: &CrateSpec) -> SceneParams {
        SceneParams {
            name: "crate".to_owned(),
            objects: vec![crate_box(c, [CRATE_PICK_X, 0.0, c.size[2] / 2.0])],
            targets: vec![crate_place_target(c)],
            noslip_iterations: NOSLIP_ITERATIONS,
            ..SceneParams::dual_panda()
        }
    }

    /// Crate picking with the crate on a raised support (paper §V-B, Fig. 8).
    pub fn crate_high() -> SceneParams {
        SceneParams::crate_high_with(&CrateSpec::default(), CRATE_SUPPORT_HEIGHT)
    }

    /// [`SceneParams::crate_high`] with another crate on a support `support_height` m high.
    pub fn crate_high_with(c: &CrateSpec, support_height: f64) -> SceneParams {
        let (h, s) = (c.size[2], support_height);
        SceneParams {
            name: "crate_high".to_owned(),
            objects: vec![crate_box(c, [CRATE_PICK_X, 0.0, s + h / 2.0])],
            fixtures: vec![Fixture {
                name: "crate_support".to_owned(),
                size: [CRATE_SUPPORT_SIZE[0], CRATE_SUPPORT_SIZE[1], s],
                pos: [CRATE_PICK_X, 0.0, s / 2.0],
            }],
            targets: vec![crate_place_target(c)],
            noslip_iterations: NOSLIP_ITERATIONS,
            ..SceneParams::dual_panda()
        }
    }

    /// Object hand-over (paper §V-C): a box in front of the right arm, a place pose on the
    /// centre line, and a final place pose in front of the left arm.
    pub fn handover() -> SceneParams {
        let b = HANDOVER_BOX_SIZE;
        let y = HANDOVER_ARM_SEPARATION / 2.0 - 0.15;
        let marker = [b / 2.0 + 0.005, b / 2.0 + 0.005, 0.002];
        SceneParams {
            name: "handover".to_owned(),
            arm_separation: HANDOVER_ARM_SEPARATION,
            end_effector: EndEffector::Gripper,
            objects: vec![FreeBox {
                name: "box".to_owned(),
                size: [b, b, b],
                mass: 0.1,
                pos: [0.45, y, b / 2.0],
                friction: 1.0,
                rgba: [0.85, 0.35, 0.2, 1.0],
            }],
            targets: vec![
                Target {
                    name: "box_handover".to_owned(),
                    pos: [0.45, 0.0, b / 2.0],
                    half_size: marker,
                },
                Target {
                    name: "box_place".to_owned(),
                    pos: [0.45, -y, b / 2.0],
                    half_size: marker,
                },
            ],
            noslip_iterations: NOSLIP_ITERATIONS,
            ..SceneParams::dual_panda()
        }
    }

    /// The scenes committed under `models/`.
    pub fn all() -> Vec<SceneParams> {
        vec![
            SceneParams::dual_panda(),
            SceneParams::crate_scene(),
            SceneParams::crate_high(),
            SceneParams::handover(),
        ]
    }

    /// Base position of an arm in the world frame, m.
    pub fn base_pos(&self, side: Side) -> [f64; 3] {
        [0.0, side.y_sign() * self.arm_separation / 2.0, 0.0]
    }
}

/// The crate of the crate scenes: its size, mass and surface friction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrateSpec {
    /// Full size along x, y (between the plates) and z, m ([`CRATE_SIZE`]).
    #[serde(rename = "size_m")]
    pub size: [f64; 3],
    /// Mass, kg ([`CRATE_MASS`]).
    #[serde(rename = "mass_kg")]
    pub mass: f64,
    /// Sliding friction of its surface against the pads and the table (1.0, our choice: a
    /// plastic crate; MuJoCo uses the larger of the two geoms' coefficients).
    pub friction: f64,
}

impl Default for CrateSpec {
    fn default() -> CrateSpec {
        CrateSpec {
            size: CRATE_SIZE,
            mass: CRATE_MASS,
            friction: 1.0,
        }
    }
}

fn crate_box(c: &CrateSpec, pos: [f64; 3]) -> FreeBox {
    FreeBox {
        name: "crate".to_owned(),
        size: c.size,
        mass: c.mass,
        pos,
        friction: c.friction,
        rgba: [0.15, 0.45, 0.25, 1.0],
    }
}

fn crate_place_target(c: &CrateSpec) -> Target {
    Target {
        name: "crate_place".to_owned(),
        pos: [CRATE_PLACE_X, 0.0, c.size[2] / 2.0],
        half_size: [c.size[0] / 2.0, c.size[1] / 2.0, 0.002],
    }
}

/// The offscreen buffer size written into `<visual><global>`, pixels: 720p video.
pub const OFFSCREEN_SIZE: [u32; 2] = [1280, 720];
