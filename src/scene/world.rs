//! The rest of a scene around the arms: defaults (joint damping, foam, gripper servo), the
//! table, floor, lights, fixtures and targets, the free objects, the "ready" keyframe, and the
//! whole MJCF document.

use super::arm::{actuators, arm, gripper_coupling, ARM_CONTYPE, ENV_CONTYPE};
use super::mjcf::Element;
use super::params::{EndEffector, SceneParams};
use crate::robot::panda;
use crate::robot::Side;

impl SceneParams {
    /// The MJCF text of this scene.
    pub fn to_mjcf(&self) -> String {
        scene_xml(self)
    }
}

/// Gripper servo gains: stiffness on the opening width, N/m, and damping, N·s/m, with the force
/// limited to the Franka Hand's continuous grasping force, 70 N (Franka Emika's product data
/// for the Franka Hand: 70 N continuous, 140 N maximum): closing fully on a 5 cm box squeezes
/// it with 50 N. The speed at which the fingers move is bounded by the session
/// (`execution::SessionParams::gripper_speed_m_per_s`, the authors' 0.1 m/s).
const GRIPPER_KP: f64 = 1000.0;
const GRIPPER_KV: f64 = 20.0;
const GRIPPER_FORCE_MAX: f64 = 70.0;

/// What the arms' geoms collide with: the environment, and each other when the scene asks for
/// contacts between robot bodies ([`SceneParams::arm_contacts`]).
fn arm_affinity(params: &SceneParams) -> u32 {
    if params.arm_contacts {
        ENV_CONTYPE | ARM_CONTYPE
    } else {
        ENV_CONTYPE
    }
}

fn defaults(params: &SceneParams) -> Element {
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
                        .num("damping", panda::JOINT_DAMPING * params.arm_drag_scale)
                        .num("armature", panda::JOINT_ARMATURE * params.arm_drag_scale),
                )
                .child(
                    Element::new("geom")
                        .attr("contype", ARM_CONTYPE.to_string())
                        .attr("conaffinity", arm_affinity(params).to_string())
                        .attr("group", "1")
                        .nums("rgba", &[0.92, 0.92, 0.95, 1.0]),
                )
                .child(
                    Element::new("default")
                        .attr("class", "pad")
                        // Soft foam pad with high grip, torsional friction so a squeezed crate
                        // does not spin about the plate normal.
                        .child(
                            Element::new("geom")
                                .attr("condim", "4")
                                .nums("friction", &[params.pad_friction, 0.02, 0.0001])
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
                                .nums("friction", &[params.pad_friction, 0.02, 0.0001])
                                .nums("solref", &params.foam_solref)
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

pub(super) fn scene_xml(params: &SceneParams) -> String {
    let mut worldbody = Element::new("worldbody").children(environment(params));
    for side in Side::BOTH {
        worldbody = worldbody.child(arm(params, side));
    }
    worldbody = worldbody.children(objects(params));
    // Last, so that adding them moves no id of the simulated elements.
    worldbody = worldbody.children(super::cameras::elements(params));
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
        .child({
            let option = Element::new("option")
                .num("timestep", params.timestep)
                .attr("integrator", "implicit")
                .attr("cone", "elliptic")
                .num("impratio", 10.0);
            if params.noslip_iterations > 0 {
                option.num("noslip_iterations", f64::from(params.noslip_iterations))
            } else {
                option
            }
        })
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
                    // the model (mujoco::render sizes its own).
                    .num("offwidth", f64::from(super::params::OFFSCREEN_SIZE[0]))
                    .num("offheight", f64::from(super::params::OFFSCREEN_SIZE[1])),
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
        .child(defaults(params))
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
