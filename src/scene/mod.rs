//! Dual-Panda MJCF scenes, generated from one arm description and a few scene parameters.
//!
//! Left and right are the same arm with a different name prefix and base pose: nothing is
//! written twice. The generated files are committed under `models/` (so that
//! `mujoco-simulate models/<scene>.xml` opens them), and a test fails when they drift from
//! this generator. `simple model generate` rewrites them.

pub mod cameras;
pub mod mjcf;
pub mod panda;

use mjcf::Element;
use panda::LinkInertial;

/// The two arms, named from the viewpoint of a person facing the robots: right is +y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The prefix of every name belonging to this arm.
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Left => "left_",
            Side::Right => "right_",
        }
    }

    /// The side of y the arm is mounted on.
    pub fn y_sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Position in [`Side::BOTH`]: the arm's index in a dual-arm session (left 0, right 1).
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

impl std::str::FromStr for Side {
    type Err = String;
    fn from_str(s: &str) -> Result<Side, String> {
        match s {
            "left" => Ok(Side::Left),
            "right" => Ok(Side::Right),
            other => Err(format!("unknown arm {other:?}: expected left or right")),
        }
    }
}

/// What is mounted on the flange.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndEffector {
    /// Nothing: the bare flange (for checks against the published link dynamics).
    None,
    /// The flat plate of the crate experiments [TUD], with a high-friction pad.
    Plate,
    /// A parallel gripper like the Franka Hand, one actuator for the opening width.
    Gripper,
}

/// A free box in the scene (the crate or the hand-over box).
#[derive(Debug, Clone, PartialEq)]
pub struct FreeBox {
    pub name: String,
    /// Full size along x, y, z, m.
    pub size: [f64; 3],
    /// kg.
    pub mass: f64,
    /// Initial position of its centre, world frame, m.
    pub pos: [f64; 3],
    /// Sliding friction coefficient.
    pub friction: f64,
    pub rgba: [f64; 4],
}

/// A fixed box in the scene (a raised support, a wall).
#[derive(Debug, Clone, PartialEq)]
pub struct Fixture {
    pub name: String,
    /// Full size, m.
    pub size: [f64; 3],
    /// Centre, world frame, m.
    pub pos: [f64; 3],
}

/// A named target pose, drawn as a translucent marker that collides with nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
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
    pub end_effector: EndEffector,
    /// Height of the table top above the floor, m. The world origin is on the table top,
    /// midway between the arm bases.
    pub table_height: f64,
    /// Table top extent along x (from its back edge to its front edge), m.
    pub table_x: [f64; 2],
    /// Table width along y, m.
    pub table_width: f64,
    pub objects: Vec<FreeBox>,
    pub fixtures: Vec<Fixture>,
    pub targets: Vec<Target>,
    /// Simulation step, s: the 1 kHz rate of the Panda's torque interface [LF kDeltaT].
    pub timestep: f64,
}

/// The default arm separation, m: the middle of the 1.2–1.3 m range the crate squeeze needs.
pub const DEFAULT_ARM_SEPARATION: f64 = 1.25;

/// The bottle crate: a European beverage crate footprint of 0.40 × 0.30 m, 0.28 m tall, 1.5 kg
/// (the footprint of the standard European crate, e.g. de.wikipedia "Getränkekiste"; height and
/// mass are not published, so a choice within a typical 0.27–0.32 m, 1.5–2.5 kg:
/// the light end, since the plates hold it by friction alone).
/// Its long side lies along y, between the plates.
pub const CRATE_SIZE: [f64; 3] = [0.30, 0.40, 0.28];
pub const CRATE_MASS: f64 = 1.5;
/// Where the crate is picked (x forward of the bases) and placed, m. The recorded picks are
/// at x ≈ 0.55 m (the authors' SIMPLe crate recordings).
pub const CRATE_PICK_X: f64 = 0.55;
pub const CRATE_PLACE_X: f64 = 0.25;
/// Footprint of the raised support in `crate_high` along x and y, m: narrower than the crate,
/// so that the plates reach its sides and the crate placed at `CRATE_PLACE_X` lands clear of
/// the support even when it tilts in the grasp (its near edge is 9 cm beyond the placed crate).
pub const CRATE_SUPPORT_SIZE: [f64; 2] = [0.12, 0.28];
/// Height of the raised support in `crate_high`, m.
pub const CRATE_SUPPORT_HEIGHT: f64 = 0.12;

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
            timestep: 0.001,
        }
    }

    /// Crate picking (paper §V-A and §V-B): the crate on the table between the plates.
    pub fn crate_scene() -> SceneParams {
        let h = CRATE_SIZE[2];
        SceneParams {
            name: "crate".to_owned(),
            objects: vec![crate_box([CRATE_PICK_X, 0.0, h / 2.0])],
            targets: vec![crate_place_target()],
            ..SceneParams::dual_panda()
        }
    }

    /// Crate picking with the crate on a raised support (paper §V-B, Fig. 8).
    pub fn crate_high() -> SceneParams {
        let h = CRATE_SIZE[2];
        let s = CRATE_SUPPORT_HEIGHT;
        SceneParams {
            name: "crate_high".to_owned(),
            objects: vec![crate_box([CRATE_PICK_X, 0.0, s + h / 2.0])],
            fixtures: vec![Fixture {
                name: "crate_support".to_owned(),
                size: [CRATE_SUPPORT_SIZE[0], CRATE_SUPPORT_SIZE[1], s],
                pos: [CRATE_PICK_X, 0.0, s / 2.0],
            }],
            targets: vec![crate_place_target()],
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

    /// The MJCF text of this scene.
    pub fn to_mjcf(&self) -> String {
        scene_xml(self)
    }
}

fn crate_box(pos: [f64; 3]) -> FreeBox {
    FreeBox {
        name: "crate".to_owned(),
        size: CRATE_SIZE,
        mass: CRATE_MASS,
        pos,
        friction: 1.0,
        rgba: [0.15, 0.45, 0.25, 1.0],
    }
}

fn crate_place_target() -> Target {
    Target {
        name: "crate_place".to_owned(),
        pos: [CRATE_PLACE_X, 0.0, CRATE_SIZE[2] / 2.0],
        half_size: [CRATE_SIZE[0] / 2.0, CRATE_SIZE[1] / 2.0, 0.002],
    }
}

/// The offscreen buffer size written into `<visual><global>`, pixels: 720p video.
pub const OFFSCREEN_SIZE: [u32; 2] = [1280, 720];

/// Collision filtering: the environment (table, floor, objects) collides with everything; arm
/// geoms collide with the environment only, never with each other. The real robot guards
/// against self-collision in firmware, so the model does not spend contacts on it.
const ENV_CONTYPE: u32 = 1;
const ARM_CONTYPE: u32 = 2;

/// Unit quaternion (w, x, y, z) of a rotation by `angle` about a principal axis.
fn axis_quat(axis: usize, angle: f64) -> [f64; 4] {
    let mut q = [(angle / 2.0).cos(), 0.0, 0.0, 0.0];
    q[1 + axis] = (angle / 2.0).sin();
    q
}

fn inertial(link: &LinkInertial) -> Element {
    Element::new("inertial")
        .nums("pos", &link.com)
        .num("mass", link.mass)
        .nums("fullinertia", &link.inertia)
}

fn capsule(from: [f64; 3], to: [f64; 3], radius: f64) -> Element {
    let mut ft = from.to_vec();
    ft.extend_from_slice(&to);
    Element::new("geom")
        .attr("type", "capsule")
        .nums("fromto", &ft)
        .num("size", radius)
}

/// Collision capsules per link, in the link's MDH frame: a coarse hull of the Panda's shape
/// (radii 4.5–6 cm), enough for contact with the table and the objects.
fn link_geoms(link: usize) -> Vec<Element> {
    match link {
        0 => vec![capsule([-0.04, 0.0, 0.05], [-0.04, 0.0, 0.14], 0.07)],
        1 => vec![capsule([0.0, 0.0, -0.19], [0.0, 0.0, -0.03], 0.06)],
        2 => vec![capsule([0.0, 0.0, 0.0], [0.0, -0.15, 0.0], 0.06)],
        3 => vec![
            capsule([0.0, 0.0, -0.14], [0.0, 0.0, -0.02], 0.06),
            capsule([0.0, 0.0, 0.0], [0.0825, 0.0, 0.0], 0.055),
        ],
        4 => vec![capsule([0.0, 0.0, 0.0], [-0.0825, 0.08, 0.0], 0.055)],
        5 => vec![capsule([0.0, 0.0, -0.28], [0.0, 0.0, -0.03], 0.05)],
        6 => vec![capsule([0.0, 0.0, 0.0], [0.088, 0.0, 0.0], 0.045)],
        _ => vec![capsule([0.0, 0.0, 0.0], [0.0, 0.0, 0.07], 0.045)],
    }
}

/// The body of link `i` (1–7) placed by MDH row i−1, with its joint.
fn link_body(prefix: &str, i: usize) -> Element {
    let row = panda::MDH[i - 1];
    // Rx(α)·Tx(a)·Tz(d): the origin is at (a, −sin α·d, cos α·d) in the parent frame.
    let pos = [row.a, -row.alpha.sin() * row.d, row.alpha.cos() * row.d];
    let range = panda::JOINT_RANGE[i - 1];
    let mut body = Element::new("body")
        .attr("name", format!("{prefix}link{i}"))
        .nums("pos", &pos);
    if row.alpha != 0.0 {
        body = body.nums("quat", &axis_quat(0, row.alpha));
    }
    body.child(inertial(&panda::LINKS[i]))
        .child(
            Element::new("joint")
                .attr("name", format!("{prefix}joint{i}"))
                .nums("range", &range)
                .num("frictionloss", panda::JOINT_FRICTION_LOSS[i - 1]),
        )
        .children(link_geoms(i))
}

/// The end-effector body mounted on the flange, with its `ee` site.
fn end_effector(prefix: &str, ee: EndEffector) -> Option<Element> {
    let flange = [0.0, 0.0, panda::FLANGE_D];
    match ee {
        // The bare flange is the tool centre point; its `ee` site is added by `arm`.
        EndEffector::None => None,
        EndEffector::Plate => {
            let thickness = PLATE_FOAM_THICKNESS;
            Some(
                Element::new("body")
                    .attr("name", format!("{prefix}plate"))
                    .nums("pos", &flange)
                    .child(
                        Element::new("inertial")
                            .nums("pos", &panda::PLATE.com)
                            .num("mass", panda::PLATE.mass)
                            .nums("diaginertia", &panda::PLATE.inertia[..3]),
                    )
                    // The mount between flange and pad: a flat cylinder that ends at the pad's
                    // back face (a capsule's round cap would stick out through the pad).
                    .child(
                        Element::new("geom")
                            .attr("type", "cylinder")
                            .nums(
                                "fromto",
                                &[0.0, 0.0, 0.0, 0.0, 0.0, panda::PLATE_OFFSET - thickness],
                            )
                            .num("size", 0.035),
                    )
                    .child(
                        Element::new("geom")
                            .attr("name", format!("{prefix}plate_pad"))
                            .attr("class", "foam")
                            .attr("type", "box")
                            .nums("size", &[0.07, 0.07, thickness / 2.0])
                            .nums("pos", &[0.0, 0.0, panda::PLATE_OFFSET - thickness / 2.0]),
                    )
                    .child(
                        Element::new("site")
                            .attr("name", format!("{prefix}ee"))
                            .nums("pos", &[0.0, 0.0, panda::PLATE_OFFSET]),
                    ),
            )
        }
        EndEffector::Gripper => {
            let finger = |n: usize, sign: f64| {
                Element::new("body")
                    .attr("name", format!("{prefix}finger{n}"))
                    .nums("pos", &[0.0, 0.0, panda::FINGER_BASE_OFFSET])
                    .child(
                        Element::new("inertial")
                            .nums("pos", &panda::FINGER.com)
                            .num("mass", panda::FINGER.mass)
                            .nums("diaginertia", &panda::FINGER.inertia[..3]),
                    )
                    .child(
                        Element::new("joint")
                            .attr("name", format!("{prefix}finger_joint{n}"))
                            .attr("class", "finger")
                            .nums("axis", &[0.0, sign, 0.0]),
                    )
                    .child(
                        Element::new("geom")
                            .attr("name", format!("{prefix}finger{n}_pad"))
                            .attr("class", "pad")
                            .attr("type", "box")
                            .nums("size", &[0.01, 0.005, 0.022])
                            .nums("pos", &[0.0, sign * 0.005, 0.027]),
                    )
            };
            Some(
                Element::new("body")
                    .attr("name", format!("{prefix}hand"))
                    .nums("pos", &flange)
                    .nums("quat", &axis_quat(2, panda::HAND_YAW))
                    .child(inertial(&panda::HAND))
                    .child(
                        Element::new("geom")
                            .attr("type", "box")
                            .nums("size", &[0.03, 0.1, 0.025])
                            .nums("pos", &[0.0, 0.0, 0.03]),
                    )
                    .child(
                        Element::new("site")
                            .attr("name", format!("{prefix}ee"))
                            .nums("pos", &[0.0, 0.0, panda::HAND_TCP_OFFSET]),
                    )
                    .child(finger(1, 1.0))
                    .child(finger(2, -1.0)),
            )
        }
    }
}

/// One arm: link 0 on the table at the base pose, links 1–7, flange site, end-effector.
fn arm(params: &SceneParams, side: Side) -> Element {
    let p = side.prefix();
    // Innermost first: link 7 carries the flange site and the end-effector.
    let mut link7 = link_body(p, 7).child(
        Element::new("site")
            .attr("name", format!("{p}flange"))
            .nums("pos", &[0.0, 0.0, panda::FLANGE_D]),
    );
    match end_effector(p, params.end_effector) {
        Some(ee) => link7 = link7.child(ee),
        None => {
            link7 = link7.child(
                Element::new("site")
                    .attr("name", format!("{p}ee"))
                    .nums("pos", &[0.0, 0.0, panda::FLANGE_D]),
            )
        }
    }
    let chain = (1..7)
        .rev()
        .fold(link7, |child, i| link_body(p, i).child(child));
    Element::new("body")
        .attr("name", format!("{p}link0"))
        .attr("childclass", "panda")
        .nums("pos", &params.base_pos(side))
        .child(inertial(&panda::LINKS[0]))
        .child(
            Element::new("site")
                .attr("name", format!("{p}base"))
                .attr("class", "marker"),
        )
        .children(link_geoms(0))
        .child(chain)
}

fn actuators(params: &SceneParams, side: Side) -> Vec<Element> {
    let p = side.prefix();
    let mut out: Vec<Element> = (1..=7)
        .map(|i| {
            let t = panda::TORQUE_MAX[i - 1];
            Element::new("motor")
                .attr("name", format!("{p}motor{i}"))
                .attr("joint", format!("{p}joint{i}"))
                .num("gear", 1.0)
                .attr("ctrllimited", "true")
                .nums("ctrlrange", &[-t, t])
        })
        .collect();
    if params.end_effector == EndEffector::Gripper {
        out.push(
            Element::new("general")
                .attr("name", format!("{p}gripper"))
                .attr("tendon", format!("{p}gripper_opening"))
                .attr("class", "gripper"),
        );
    }
    out
}

/// Thickness of the plates' foam layer, m, and its contact softness (MuJoCo solref: time
/// constant, s, and damping ratio). Measured with a 50 N squeeze on the crate
/// (`tests/crate_grasp.rs`): see the test for the compression it gives.
pub const PLATE_FOAM_THICKNESS: f64 = 0.04;
const FOAM_SOLREF: [f64; 2] = [0.2, 1.0];

/// Gripper servo gains: stiffness on the opening width, N/m, and damping, N·s/m. With the
/// 70 N force limit of the Franka Hand's continuous grasp (datasheet), closing fully on a
/// 5 cm box squeezes it with 50 N.
const GRIPPER_KP: f64 = 1000.0;
const GRIPPER_KV: f64 = 20.0;
const GRIPPER_FORCE_MAX: f64 = 70.0;

fn defaults() -> Element {
    let t = panda::GRIPPER_MAX_OPENING;
    Element::new("default")
        .child(
            Element::new("default")
                .attr("class", "panda")
                .child(
                    Element::new("joint")
                        .attr("type", "hinge")
                        .nums("axis", &[0.0, 0.0, 1.0])
                        .attr("limited", "true")
                        .num("damping", panda::JOINT_DAMPING)
                        .num("armature", panda::JOINT_ARMATURE),
                )
                .child(
                    Element::new("geom")
                        .attr("contype", ARM_CONTYPE.to_string())
                        .attr("conaffinity", ENV_CONTYPE.to_string())
                        .attr("group", "1")
                        .nums("rgba", &[0.92, 0.92, 0.95, 1.0]),
                )
                .child(
                    Element::new("default")
                        .attr("class", "pad")
                        // Soft foam pad with high grip: friction 1.5, torsional friction so a
                        // squeezed crate does not spin about the plate normal.
                        .child(
                            Element::new("geom")
                                .attr("condim", "4")
                                .nums("friction", &[1.5, 0.02, 0.0001])
                                .nums("solref", &[0.01, 1.0])
                                .nums("rgba", &[0.2, 0.2, 0.2, 1.0]),
                        ),
                )
                .child(
                    Element::new("default")
                        .attr("class", "foam")
                        // The plates' soft foam layer (paper §V: "a layer of soft foam for
                        // reducing the interaction forces during impacts"): a soft contact
                        // whose softness dominates the pair (solmix), so that a hand's squeeze
                        // compresses it by centimetres and a recording keeps that squeeze.
                        .child(
                            Element::new("geom")
                                .attr("condim", "4")
                                .nums("friction", &[1.5, 0.02, 0.0001])
                                .nums("solref", &FOAM_SOLREF)
                                .num("solmix", 1000.0)
                                .nums("rgba", &[0.2, 0.2, 0.2, 1.0]),
                        ),
                )
                .child(
                    Element::new("default").attr("class", "finger").child(
                        Element::new("joint")
                            .attr("type", "slide")
                            .nums("range", &[0.0, t / 2.0])
                            .num("damping", 1.0)
                            .num("armature", 0.01),
                    ),
                )
                .child(
                    Element::new("default").attr("class", "gripper").child(
                        Element::new("general")
                            .attr("ctrllimited", "true")
                            .nums("ctrlrange", &[0.0, t])
                            .attr("forcelimited", "true")
                            .nums("forcerange", &[-GRIPPER_FORCE_MAX, GRIPPER_FORCE_MAX])
                            .attr("biastype", "affine")
                            .nums("gainprm", &[GRIPPER_KP])
                            .nums("biasprm", &[0.0, -GRIPPER_KP, -GRIPPER_KV]),
                    ),
                ),
        )
        .child(
            Element::new("default").attr("class", "marker").child(
                Element::new("site")
                    .attr("type", "box")
                    .nums("size", &[0.01, 0.01, 0.01])
                    .nums("rgba", &[0.9, 0.6, 0.1, 0.3])
                    .attr("group", "2"),
            ),
        )
}

fn environment(params: &SceneParams) -> Vec<Element> {
    let h = params.table_height;
    let [x0, x1] = params.table_x;
    let mut out = vec![
        Element::new("light")
            .nums("pos", &[0.5, 0.0, 2.5])
            .nums("dir", &[0.0, 0.0, -1.0])
            .attr("directional", "true"),
        Element::new("geom")
            .attr("name", "floor")
            .attr("type", "plane")
            .nums("size", &[3.0, 3.0, 0.1])
            .nums("pos", &[0.0, 0.0, -h])
            .attr("material", "floor"),
        Element::new("geom")
            .attr("name", "table")
            .attr("type", "box")
            .nums(
                "size",
                &[(x1 - x0) / 2.0, params.table_width / 2.0, h / 2.0],
            )
            .nums("pos", &[(x0 + x1) / 2.0, 0.0, -h / 2.0])
            .attr("material", "table"),
    ];
    for s in &params.fixtures {
        out.push(
            Element::new("geom")
                .attr("name", s.name.clone())
                .attr("type", "box")
                .nums("size", &s.size.map(|v| v / 2.0))
                .nums("pos", &s.pos)
                .attr("material", "table"),
        );
    }
    for t in &params.targets {
        out.push(
            Element::new("site")
                .attr("name", t.name.clone())
                .attr("class", "marker")
                .nums("size", &t.half_size)
                .nums("pos", &t.pos),
        );
    }
    out
}

/// The free objects, written after the arms so that their coordinates follow the arms' in
/// qpos (the keyframe relies on this order).
fn objects(params: &SceneParams) -> Vec<Element> {
    let mut out = Vec::new();
    for o in &params.objects {
        out.push(
            Element::new("body")
                .attr("name", o.name.clone())
                .nums("pos", &o.pos)
                .child(Element::new("freejoint").attr("name", format!("{}_free", o.name)))
                .child(
                    Element::new("geom")
                        .attr("name", format!("{}_geom", o.name))
                        .attr("type", "box")
                        .nums("size", &o.size.map(|v| v / 2.0))
                        .num("mass", o.mass)
                        .nums("friction", &[o.friction, 0.005, 0.0001])
                        .nums("rgba", &o.rgba),
                )
                .child(
                    Element::new("site")
                        .attr("name", format!("{}_center", o.name))
                        .attr("class", "marker"),
                ),
        );
    }
    out
}

/// Tendon and equality that couple the two fingers into one opening width.
fn gripper_coupling(side: Side) -> (Element, Element) {
    let p = side.prefix();
    let tendon = Element::new("fixed")
        .attr("name", format!("{p}gripper_opening"))
        .child(
            Element::new("joint")
                .attr("joint", format!("{p}finger_joint1"))
                .num("coef", 1.0),
        )
        .child(
            Element::new("joint")
                .attr("joint", format!("{p}finger_joint2"))
                .num("coef", 1.0),
        );
    let equality = Element::new("joint")
        .attr("joint1", format!("{p}finger_joint1"))
        .attr("joint2", format!("{p}finger_joint2"))
        .nums("polycoef", &[0.0, 1.0, 0.0, 0.0, 0.0])
        .nums("solimp", &[0.95, 0.99, 0.001])
        .nums("solref", &[0.005, 1.0]);
    (tendon, equality)
}

/// The initial configuration of every arm in keyframe "ready", with the objects where the
/// scene places them.
fn ready_keyframe(params: &SceneParams) -> Element {
    let mut qpos = Vec::new();
    for _side in Side::BOTH {
        qpos.extend_from_slice(&panda::Q_READY);
        if params.end_effector == EndEffector::Gripper {
            // Fingers wide open.
            let half = panda::GRIPPER_MAX_OPENING / 2.0;
            qpos.extend_from_slice(&[half, half]);
        }
    }
    for o in &params.objects {
        qpos.extend_from_slice(&o.pos);
        qpos.extend_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    }
    let mut key = Element::new("key")
        .attr("name", "ready")
        .nums("qpos", &qpos);
    if params.end_effector == EndEffector::Gripper {
        let mut ctrl = Vec::new();
        for _side in Side::BOTH {
            ctrl.extend_from_slice(&[0.0; 7]);
            ctrl.push(panda::GRIPPER_MAX_OPENING);
        }
        key = key.nums("ctrl", &ctrl);
    }
    key
}

fn scene_xml(params: &SceneParams) -> String {
    let mut worldbody = Element::new("worldbody").children(environment(params));
    for side in Side::BOTH {
        worldbody = worldbody.child(arm(params, side));
    }
    worldbody = worldbody.children(objects(params));
    // Last, so that adding them moves no id of the simulated elements.
    worldbody = worldbody.children(cameras::elements(params));
    let mut root = Element::new("mujoco")
        .attr("model", params.name.clone())
        .comment(
            "Generated by `simple model generate` (src/scene/) from the published Panda \
             parameters; do not edit by hand.",
        )
        .child(
            Element::new("compiler")
                .attr("angle", "radian")
                .attr("autolimits", "true"),
        )
        .child(
            Element::new("option")
                .num("timestep", params.timestep)
                .attr("integrator", "implicit")
                .attr("cone", "elliptic")
                .num("impratio", 10.0),
        )
        .child(
            Element::new("size")
                .num("njmax", 500.0)
                .num("nconmax", 200.0),
        )
        .child(
            Element::new("visual").child(
                Element::new("global")
                    .num("azimuth", 180.0)
                    .num("elevation", -25.0)
                    // An offscreen buffer for 1280×720 frames, for tools that size it from
                    // the model (src/mujoco/render.rs sizes its own).
                    .num("offwidth", f64::from(OFFSCREEN_SIZE[0]))
                    .num("offheight", f64::from(OFFSCREEN_SIZE[1])),
            ),
        )
        .child(
            Element::new("asset")
                .child(
                    Element::new("texture")
                        .attr("name", "grid")
                        .attr("type", "2d")
                        .attr("builtin", "checker")
                        .nums("rgb1", &[0.3, 0.32, 0.35])
                        .nums("rgb2", &[0.22, 0.24, 0.27])
                        .num("width", 256.0)
                        .num("height", 256.0),
                )
                .child(
                    Element::new("material")
                        .attr("name", "floor")
                        .attr("texture", "grid")
                        .nums("texrepeat", &[6.0, 6.0]),
                )
                .child(
                    Element::new("material")
                        .attr("name", "table")
                        .nums("rgba", &[0.55, 0.42, 0.3, 1.0]),
                ),
        )
        .child(defaults())
        .child(worldbody);
    let mut actuator = Element::new("actuator");
    for side in Side::BOTH {
        actuator = actuator.children(actuators(params, side));
    }
    if params.end_effector == EndEffector::Gripper {
        let mut tendon = Element::new("tendon");
        let mut equality = Element::new("equality");
        for side in Side::BOTH {
            let (t, e) = gripper_coupling(side);
            tendon = tendon.child(t);
            equality = equality.child(e);
        }
        root = root.child(tendon).child(equality);
    }
    root = root
        .child(actuator)
        .child(Element::new("keyframe").child(ready_keyframe(params)));
    root.render()
}
