//! The generated dual-Panda scenes against the published Panda parameters (Franka docs, Gaz et al. 2019):
//! modified-DH kinematics, masses, gravity torques, and the physical behaviour of the scenes.

mod common;

use common::{repo_path, SplitMix};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::robot::{ArmHandles, Side, ARM_DOF};
use simple_bimanual::scene::{EndEffector, SceneParams};

/// The modified (Craig) DH table of the Panda, from Franka's documentation
/// (control_parameters.rst), written here independently of src/scene/panda.rs:
/// (a, d, α) for joints 1–7, then the flange.
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.107, 0.0),
];

/// Joint limits from the same documentation.
const Q_MIN: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];

const Q_READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// Flange pose in the base frame: the product of Rx(α)·Tx(a)·Tz(d)·Rz(q) over the table.
fn mdh_flange(q: &[f64; 7]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    for (i, &(a, d, alpha)) in DH.iter().enumerate() {
        let theta = if i < 7 { q[i] } else { 0.0 };
        t *= Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        ) * Translation3::new(a, 0.0, 0.0)
            * Translation3::new(0.0, 0.0, d)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
    }
    t
}

fn site_pose(data: &Data, site: simple_bimanual::mujoco::SiteId) -> Isometry3<f64> {
    let m = nalgebra::Matrix3::from_row_slice(&data.site_mat(site));
    let r = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m));
    Isometry3::from_parts(Vector3::from(data.site_pos(site)).into(), r)
}

fn set_arm_q(data: &mut Data, arm: &ArmHandles, q: &[f64; 7]) {
    for (&adr, &qi) in arm.qpos_adr.iter().zip(q) {
        data.qpos_mut()[adr] = qi;
    }
}

fn bare_arms() -> Model {
    let scene = SceneParams {
        end_effector: EndEffector::None,
        ..SceneParams::dual_panda()
    };
    Model::from_xml_str(&scene.to_mjcf()).unwrap()
}

#[test]
fn committed_scenes_match_the_generator() {
    for scene in SceneParams::all() {
        let path = repo_path(&format!("models/{}.xml", scene.name));
        let committed = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e}; run `simple model generate`", path.display()));
        assert!(
            committed == scene.to_mjcf(),
            "{} drifted from src/scene/; run `cargo run --bin simple -- model generate`",
            path.display()
        );
    }
}

#[test]
fn flange_pose_equals_modified_dh_kinematics_for_both_arms() {
    let scene = SceneParams::dual_panda();
    let model = Model::from_xml_str(&scene.to_mjcf()).unwrap();
    let mut data = Data::new(&model).unwrap();
    let mut rng = SplitMix(20261214);
    let mut worst = (0.0f64, 0.0f64);
    for side in Side::BOTH {
        let arm = ArmHandles::resolve(&model, side).unwrap();
        let base = Isometry3::from_parts(
            Vector3::from(scene.base_pos(side)).into(),
            UnitQuaternion::identity(),
        );
        for _ in 0..150 {
            let q: [f64; 7] = std::array::from_fn(|i| rng.uniform(Q_MIN[i], Q_MAX[i]));
            set_arm_q(&mut data, &arm, &q);
            data.forward().unwrap();
            let sim = site_pose(&data, arm.flange);
            let want = base * mdh_flange(&q);
            let dp = (sim.translation.vector - want.translation.vector).norm();
            let dr = sim.rotation.angle_to(&want.rotation);
            worst = (worst.0.max(dp), worst.1.max(dr));
        }
    }
    assert!(
        worst.0 < 1e-6 && worst.1 < 1e-6,
        "worst error {worst:?} (m, rad)"
    );
}

#[test]
fn ready_pose_flange_is_where_the_datasheet_puts_it() {
    let model = Model::from_xml_file(repo_path("models/dual_panda.xml")).unwrap();
    let mut data = Data::new(&model).unwrap();
    let scene = SceneParams::dual_panda();
    for side in Side::BOTH {
        let arm = ArmHandles::resolve(&model, side).unwrap();
        set_arm_q(&mut data, &arm, &Q_READY);
        data.forward().unwrap();
        let p = data.site_pos(arm.flange);
        let b = scene.base_pos(side);
        let local = [p[0] - b[0], p[1] - b[1], p[2] - b[2]];
        let want = [0.3069, 0.0, 0.5903];
        for k in 0..3 {
            assert!((local[k] - want[k]).abs() < 1e-3, "{side:?}: {local:?}");
        }
        // The plate's surface is 5 cm further along the flange axis, which points down here.
        let ee = data.site_pos(arm.ee);
        assert!((p[2] - ee[2] - 0.05).abs() < 1e-9);
    }
}

#[test]
fn links_weigh_what_gaz_et_al_identified() {
    let model = bare_arms();
    for side in Side::BOTH {
        let total: f64 = (0..=7)
            .map(|i| model.body_mass(model.body(&format!("{}link{i}", side.prefix())).unwrap()))
            .sum();
        assert!((total - 16.69).abs() < 0.005, "{side:?}: {total} kg");
    }
    // The plate adds its 0.382 kg.
    let plate = Model::from_xml_file(repo_path("models/crate.xml")).unwrap();
    let m = plate.body_mass(plate.body("right_plate").unwrap());
    assert_eq!(m, 0.382);
}

#[test]
fn gravity_torques_at_ready_match_the_published_values() {
    // Gravity torques of the Gaz et al. (2019) dynamics at q_ready, computed in MuJoCo 2.2.2 once: (0, −1.77, −0.64, 18.57, 0.63, 1.69, 0) Nm without an EE.
    let want: [f64; 7] = [0.0, -1.77, -0.64, 18.57, 0.63, 1.69, 0.0];
    let model = bare_arms();
    let mut data = Data::new(&model).unwrap();
    for side in Side::BOTH {
        let arm = ArmHandles::resolve(&model, side).unwrap();
        set_arm_q(&mut data, &arm, &Q_READY);
    }
    data.forward().unwrap();
    for side in Side::BOTH {
        let arm = ArmHandles::resolve(&model, side).unwrap();
        for (i, &dof) in arm.dof_adr.iter().enumerate() {
            let tau = data.qfrc_bias()[dof];
            let tol = (0.05 * want[i].abs()).max(0.05);
            assert!(
                (tau - want[i]).abs() <= tol,
                "{side:?} joint {}: {tau} Nm, expected {} ± {tol}",
                i + 1,
                want[i]
            );
        }
    }
}

/// Runs both arms from the ready pose for `steps` steps, with torque = qfrc_bias when
/// `compensate`, and returns how far each arm's flange moved, m.
fn flange_drift(model: &Model, compensate: bool, steps: usize) -> [f64; 2] {
    let mut data = Data::new(model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    let arms: Vec<ArmHandles> = Side::BOTH
        .iter()
        .map(|&s| ArmHandles::resolve(model, s).unwrap())
        .collect();
    data.forward().unwrap();
    let start: Vec<[f64; 3]> = arms.iter().map(|a| data.site_pos(a.flange)).collect();
    for _ in 0..steps {
        data.step1().unwrap();
        for arm in &arms {
            for j in 0..ARM_DOF {
                let u = if compensate {
                    data.qfrc_bias()[arm.dof_adr[j]]
                } else {
                    0.0
                };
                let a = arm.actuators[j].index();
                data.ctrl_mut()[a] = u;
            }
        }
        data.step2().unwrap();
    }
    data.forward().unwrap();
    std::array::from_fn(|k| {
        let p = data.site_pos(arms[k].flange);
        let s = start[k];
        ((p[0] - s[0]).powi(2) + (p[1] - s[1]).powi(2) + (p[2] - s[2]).powi(2)).sqrt()
    })
}

#[test]
fn an_arm_falls_without_torque_and_holds_with_gravity_compensation() {
    let model = Model::from_xml_file(repo_path("models/dual_panda.xml")).unwrap();
    let steps = (1.0 / model.timestep()).round() as usize;
    let held = flange_drift(&model, true, steps);
    let fallen = flange_drift(&model, false, steps);
    for k in 0..2 {
        assert!(
            held[k] < 1e-4,
            "arm {k} drifted {} m while compensated",
            held[k]
        );
        // 18.6 Nm of gravity on joint 4 against at most 0.65 Nm of friction: it falls.
        assert!(
            fallen[k] > 0.05,
            "arm {k} moved only {} m without torque",
            fallen[k]
        );
    }
}

#[test]
fn crate_rests_on_the_table() {
    for scene in ["crate", "crate_high"] {
        let model = Model::from_xml_file(repo_path(&format!("models/{scene}.xml"))).unwrap();
        let crate_body = model.body("crate").unwrap();
        let mut data = Data::new(&model).unwrap();
        data.reset_to_key(model.key("ready").unwrap()).unwrap();
        data.forward().unwrap();
        let start = data.body_pos(crate_body);
        let arms: Vec<ArmHandles> = Side::BOTH
            .iter()
            .map(|&s| ArmHandles::resolve(&model, s).unwrap())
            .collect();
        for _ in 0..2000 {
            data.step1().unwrap();
            for arm in &arms {
                for j in 0..ARM_DOF {
                    data.ctrl_mut()[arm.actuators[j].index()] = data.qfrc_bias()[arm.dof_adr[j]];
                }
            }
            data.step2().unwrap();
        }
        let end = data.body_pos(crate_body);
        let moved = (0..3)
            .map(|k| (end[k] - start[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(moved < 1e-3, "{scene}: the crate moved {moved} m");
        assert!(
            !data.contacts().is_empty(),
            "{scene}: the crate touches its support"
        );
    }
}

#[test]
fn gripper_opening_follows_its_command_between_0_and_8_cm() {
    let model = Model::from_xml_file(repo_path("models/handover.xml")).unwrap();
    let mut data = Data::new(&model).unwrap();
    let arms: Vec<ArmHandles> = Side::BOTH
        .iter()
        .map(|&s| ArmHandles::resolve(&model, s).unwrap())
        .collect();
    let f1 = model.joint_qpos_adr(model.joint("right_finger_joint1").unwrap());
    let f2 = model.joint_qpos_adr(model.joint("right_finger_joint2").unwrap());
    let gripper = arms[1].gripper.expect("the hand-over arms carry grippers");
    assert_eq!(model.actuator_ctrl_range(gripper), Some([0.0, 0.08]));
    for width in [0.08, 0.03, 0.0] {
        data.reset_to_key(model.key("ready").unwrap()).unwrap();
        for _ in 0..1000 {
            data.step1().unwrap();
            for arm in &arms {
                for j in 0..ARM_DOF {
                    data.ctrl_mut()[arm.actuators[j].index()] = data.qfrc_bias()[arm.dof_adr[j]];
                }
                data.ctrl_mut()[arm.gripper.unwrap().index()] = width;
            }
            data.step2().unwrap();
        }
        let (a, b) = (data.qpos()[f1], data.qpos()[f2]);
        assert!(
            (a + b - width).abs() < 2e-3,
            "opening {} for {width}",
            a + b
        );
        assert!(
            (a - b).abs() < 1e-3,
            "fingers move symmetrically: {a} vs {b}"
        );
    }
}

#[test]
fn ready_keyframe_puts_arms_at_ready_and_objects_where_the_scene_says() {
    for scene in SceneParams::all() {
        let model = Model::from_xml_str(&scene.to_mjcf()).unwrap();
        let mut data = Data::new(&model).unwrap();
        data.reset_to_key(model.key("ready").unwrap()).unwrap();
        data.forward().unwrap();
        for side in Side::BOTH {
            let arm = ArmHandles::resolve(&model, side).unwrap();
            let q: Vec<f64> = arm.qpos_adr.iter().map(|&a| data.qpos()[a]).collect();
            assert_eq!(q, Q_READY, "{} {side:?}", scene.name);
        }
        for object in &scene.objects {
            let pos = data.body_pos(model.body(&object.name).unwrap());
            assert_eq!(pos, object.pos, "{} {}", scene.name, object.name);
        }
    }
}
