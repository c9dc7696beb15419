//! `simple model ...`: inspect MJCF models.

use std::fmt::Write as _;
use std::path::Path;

use super::{ArgError, CliError};
use crate::mujoco::{Data, JointType, Model, ObjKind};
use crate::robot::{ArmHandles, Pose, Side, ARM_DOF};
use crate::scene::SceneParams;

/// The name prefixes that mark the two arms of a dual-arm scene.
pub const ARM_PREFIXES: [&str; 2] = ["left_", "right_"];

/// Loads a model, turning every load problem into bad input (exit code 2).
pub fn load(path: &Path) -> Result<Model, CliError> {
    super::session_cmd::load_model(path)
}

/// Names of one kind that start with `prefix`, in id order.
fn prefixed<'a>(model: &'a Model, kind: ObjKind, prefix: &str) -> Vec<&'a str> {
    model
        .names(kind)
        .into_iter()
        .filter(|(_, n)| n.starts_with(prefix))
        .map(|(_, n)| n)
        .collect()
}

/// `simple model check FILE`: a one-screen summary of a model.
pub fn check(path: &Path) -> Result<String, CliError> {
    let model = load(path)?;
    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(w, "model       {}", path.display());
    let _ = writeln!(
        w,
        "sizes       nq {}  nv {}  nu {}  nbody {}  njnt {}  ngeom {}  nsite {}  nkey {}",
        model.nq(),
        model.nv(),
        model.nu(),
        model.nbody(),
        model.njnt(),
        model.ngeom(),
        model.nsite(),
        model.nkey()
    );
    let _ = writeln!(w, "timestep    {} s", model.timestep());
    let _ = writeln!(w, "integrator  {}", model.integrator());
    let g = model.gravity();
    let _ = writeln!(w, "gravity     ({}, {}, {}) m/s^2", g[0], g[1], g[2]);
    let mut arms = 0;
    for prefix in ARM_PREFIXES {
        let joints = prefixed(&model, ObjKind::Joint, prefix);
        let actuators = prefixed(&model, ObjKind::Actuator, prefix);
        let sites = prefixed(&model, ObjKind::Site, prefix);
        if joints.is_empty() && actuators.is_empty() {
            continue;
        }
        arms += 1;
        let _ = writeln!(
            w,
            "arm {:<7} {} joints, {} actuators, sites: {}",
            prefix.trim_end_matches('_'),
            joints.len(),
            actuators.len(),
            if sites.is_empty() {
                "none".to_owned()
            } else {
                sites.join(", ")
            }
        );
    }
    if arms == 0 {
        let _ = writeln!(w, "arms        none (no joints named left_* or right_*)");
    }
    for warning in model.load_warnings() {
        let _ = writeln!(w, "warning     {warning}");
    }
    Ok(out)
}

fn arm_handles(model: &Model, side: Side) -> Result<ArmHandles, CliError> {
    ArmHandles::resolve(model, side).map_err(CliError::bad_input)
}

/// Frames of one arm reported by `model fk`.
#[derive(Debug, serde::Serialize)]
pub struct ArmFrames {
    /// The flange frame (Franka's, 0.107 m past joint 7).
    pub flange: Pose,
    /// The tool centre point of the mounted end-effector.
    pub ee: Pose,
}

/// Output of `model fk`: the frames in the arm's base frame and in the world frame.
#[derive(Debug, serde::Serialize)]
pub struct FkReport {
    /// Relative to the arm's link 0, comparable with Franka's published kinematics.
    pub base: ArmFrames,
    /// In the world frame of the scene.
    pub world: ArmFrames,
}

/// Forward kinematics of one arm at `q` (other joints at the model's default).
pub fn forward_kinematics(
    model: &Model,
    side: Side,
    q: &[f64; ARM_DOF],
) -> Result<FkReport, CliError> {
    let arm = arm_handles(model, side)?;
    for (i, (&qi, &j)) in q.iter().zip(&arm.joints).enumerate() {
        if let Some([lo, hi]) = model.joint_range(j) {
            if qi < lo || qi > hi {
                return Err(ArgError::JointRange {
                    joint: i + 1,
                    value: qi,
                    lo,
                    hi,
                }
                .into());
            }
        }
    }
    let mut data = Data::new(model).map_err(engine)?;
    for (&adr, &qi) in arm.qpos_adr.iter().zip(q) {
        data.qpos_mut()[adr] = qi;
    }
    data.forward().map_err(engine)?;
    let base = Pose::from_pos_quat(data.body_pos(arm.base), data.body_quat(arm.base));
    let site = |s| Pose::from_pos_mat(data.site_pos(s), data.site_mat(s));
    let world = ArmFrames {
        flange: site(arm.flange),
        ee: site(arm.ee),
    };
    Ok(FkReport {
        base: ArmFrames {
            flange: world.flange.relative_to(&base),
            ee: world.ee.relative_to(&base),
        },
        world,
    })
}

/// `simple model fk SCENE --arm SIDE --q ...`: JSON of the flange and TCP poses.
pub fn fk(path: &Path, side: Side, q: &[f64; ARM_DOF]) -> Result<String, CliError> {
    let model = load(path)?;
    let report = forward_kinematics(&model, side, q)?;
    Ok(to_json(&report))
}

fn to_json(value: &impl serde::Serialize) -> String {
    crate::io::json::to_pretty(value)
}

fn engine(e: crate::mujoco::MjError) -> CliError {
    CliError::failure(e)
}

/// One arm in `model info`.
#[derive(Debug, serde::Serialize)]
pub struct ArmInfo {
    /// `left` or `right`.
    pub side: &'static str,
    /// Mass of everything carried by the arm (links 0–7 and end-effector), kg.
    pub total_mass_kg: f64,
    /// Mass of links 0–7 only, kg.
    pub links_mass_kg: f64,
    /// [min, max] of joints 1–7, rad; ±∞ for an unlimited joint.
    pub joint_range_rad: Vec<[f64; 2]>,
    /// Upper control bound of motors 1–7 (torque motors with unit gear, so Nm); ∞ if unbounded.
    pub torque_limit_nm: Vec<f64>,
    /// Whether the arm has a gripper actuator.
    pub has_gripper: bool,
}

/// A free object in `model info`.
#[derive(Debug, serde::Serialize)]
pub struct ObjectInfo {
    /// Name of the object's body.
    pub name: String,
    /// Mass of that body alone, kg.
    pub mass_kg: f64,
    /// Initial position in the world frame, m.
    pub pos_m: [f64; 3],
}

/// A target site (a place pose) in `model info`.
#[derive(Debug, serde::Serialize)]
pub struct TargetInfo {
    /// Site name.
    pub name: String,
    /// Position in the world frame, m.
    pub pos_m: [f64; 3],
}

/// Output of `model info`.
#[derive(Debug, serde::Serialize)]
pub struct ModelInfo {
    /// The arms found, left first.
    pub arms: Vec<ArmInfo>,
    /// Bodies on a free joint.
    pub objects: Vec<ObjectInfo>,
    /// Sites fixed to the world body.
    pub targets: Vec<TargetInfo>,
}

/// Collects per-arm masses and limits, and the scene's objects and targets.
pub fn model_info(model: &Model) -> Result<ModelInfo, CliError> {
    let mut arms = Vec::new();
    for side in Side::BOTH {
        let Ok(arm) = ArmHandles::resolve(model, side) else {
            continue;
        };
        let mut total = 0.0;
        let mut links = 0.0;
        for (id, name) in model.names(ObjKind::Body) {
            if let Some(rest) = name.strip_prefix(side.prefix()) {
                let body = model.body_at(id).map_err(engine)?;
                total += model.body_mass(body);
                if rest
                    .strip_prefix("link")
                    .is_some_and(|n| n.parse::<u8>().is_ok())
                {
                    links += model.body_mass(body);
                }
            }
        }
        arms.push(ArmInfo {
            side: side.name(),
            total_mass_kg: total,
            links_mass_kg: links,
            joint_range_rad: arm
                .joints
                .iter()
                .map(|&j| {
                    model
                        .joint_range(j)
                        .unwrap_or([f64::NEG_INFINITY, f64::INFINITY])
                })
                .collect(),
            torque_limit_nm: arm
                .actuators
                .iter()
                .map(|&a| model.actuator_ctrl_range(a).map_or(f64::INFINITY, |r| r[1]))
                .collect(),
            has_gripper: arm.gripper.is_some(),
        });
    }
    let mut data = Data::new(model).map_err(engine)?;
    data.forward().map_err(engine)?;
    let mut objects = Vec::new();
    for (_, name) in model.names(ObjKind::Joint) {
        let joint = model.joint(name).map_err(engine)?;
        if model.joint_type(joint) != JointType::Free {
            continue;
        }
        let body = model.joint_body(joint);
        objects.push(ObjectInfo {
            name: model
                .name(ObjKind::Body, body.index())
                .unwrap_or(name)
                .to_owned(),
            mass_kg: model.body_mass(body),
            pos_m: data.body_pos(body),
        });
    }
    let world = model.body_at(0).map_err(engine)?;
    let mut targets = Vec::new();
    for (_, name) in model.names(ObjKind::Site) {
        let site = model.site(name).map_err(engine)?;
        if model.site_body(site) == world {
            targets.push(TargetInfo {
                name: name.to_owned(),
                pos_m: data.site_pos(site),
            });
        }
    }
    Ok(ModelInfo {
        arms,
        objects,
        targets,
    })
}

/// `simple model info SCENE`: JSON of per-arm masses and limits, objects and targets.
pub fn info(path: &Path) -> Result<String, CliError> {
    let model = load(path)?;
    Ok(to_json(&model_info(&model)?))
}

/// `simple model generate --out DIR`: writes every scene's MJCF into DIR, atomically.
pub fn generate(out: &Path) -> Result<String, CliError> {
    super::check_writable(out)?;
    let mut report = String::new();
    for scene in SceneParams::all() {
        let xml = scene.to_mjcf();
        // Check that MuJoCo compiles it before it replaces a working file: a scene that does
        // not is a bug of the generator.
        Model::from_xml_str(&xml).map_err(CliError::failure)?;
        let path = out.join(format!("{}.xml", scene.name));
        crate::io::write_atomic(&path, xml.as_bytes()).map_err(CliError::bad_input)?;
        let _ = writeln!(report, "wrote {}", path.display());
    }
    Ok(report)
}
