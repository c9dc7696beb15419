//! [`ArmHandles`]: the ids of one arm's joints, actuators and sites, looked up by name once so
//! that the control loop never searches by name.

use crate::mujoco::{ActuatorId, BodyId, JointId, Model, ObjKind, SiteId};
use crate::scene::Side;

/// Joints of one Panda arm.
pub const ARM_DOF: usize = 7;

/// Everything the controller needs to address one arm in a [`Model`].
#[derive(Debug, Clone, PartialEq)]
pub struct ArmHandles {
    pub side: Side,
    pub joints: [JointId; ARM_DOF],
    /// qpos address of each joint (hinges: one coordinate each).
    pub qpos_adr: [usize; ARM_DOF],
    /// qvel / dof address of each joint.
    pub dof_adr: [usize; ARM_DOF],
    pub actuators: [ActuatorId; ARM_DOF],
    /// Link 0: the arm's base frame.
    pub base: BodyId,
    /// The flange frame, 0.107 m past joint 7.
    pub flange: SiteId,
    /// The tool centre point of the mounted end-effector.
    pub ee: SiteId,
    /// Gripper actuator, if the arm carries one.
    pub gripper: Option<ActuatorId>,
}

/// A part of an arm that the model lacks: the model is not a scene this crate can drive.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the model has no {kind} named {name:?}, so it has no complete {side} arm: each arm needs \
     joints {p}joint1..7, motors {p}motor1..7, a body {p}link0 and sites {p}flange and {p}ee \
     (arm prefixes left_ and right_; `simple model generate` writes such scenes)",
    side = .side.name(),
    p = .side.prefix()
)]
pub struct MissingArmPart {
    /// The arm being resolved.
    pub side: Side,
    /// What was looked up: joint, actuator, body or site.
    pub kind: ObjKind,
    /// The name that was not found.
    pub name: String,
}

impl ArmHandles {
    /// Resolves `<side>_joint1..7`, `<side>_motor1..7`, `<side>_link0`, `<side>_flange` and
    /// `<side>_ee` (and `<side>_gripper` if present). A missing name is an error.
    pub fn resolve(model: &Model, side: Side) -> Result<ArmHandles, MissingArmPart> {
        let p = side.prefix();
        let missing = |kind: ObjKind, name: String| MissingArmPart { side, kind, name };
        let joint = |name: String| {
            model
                .joint(&name)
                .map_err(|_| missing(ObjKind::Joint, name))
        };
        let actuator = |name: String| {
            model
                .actuator(&name)
                .map_err(|_| missing(ObjKind::Actuator, name))
        };
        let site = |name: String| model.site(&name).map_err(|_| missing(ObjKind::Site, name));
        let mut joints = Vec::with_capacity(ARM_DOF);
        let mut actuators = Vec::with_capacity(ARM_DOF);
        for i in 1..=ARM_DOF {
            joints.push(joint(format!("{p}joint{i}"))?);
            actuators.push(actuator(format!("{p}motor{i}"))?);
        }
        let joints: [JointId; ARM_DOF] = joints.try_into().expect("seven joints");
        let actuators: [ActuatorId; ARM_DOF] = actuators.try_into().expect("seven actuators");
        let base_name = format!("{p}link0");
        Ok(ArmHandles {
            side,
            qpos_adr: joints.map(|j| model.joint_qpos_adr(j)),
            dof_adr: joints.map(|j| model.joint_dof_adr(j)),
            joints,
            actuators,
            base: model
                .body(&base_name)
                .map_err(|_| missing(ObjKind::Body, base_name))?,
            flange: site(format!("{p}flange"))?,
            ee: site(format!("{p}ee"))?,
            gripper: model.actuator(&format!("{p}gripper")).ok(),
        })
    }
}

/// A rigid pose: position, m, and unit quaternion w, x, y, z (w ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pose {
    pub pos: [f64; 3],
    pub quat: [f64; 4],
}

impl Pose {
    /// From a position and a row-major rotation matrix (MuJoCo's `site_xmat` layout).
    pub fn from_pos_mat(pos: [f64; 3], mat: [f64; 9]) -> Pose {
        let m = nalgebra::Matrix3::from_row_slice(&mat);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(m),
        );
        Pose::from_iso(&nalgebra::Isometry3::from_parts(pos.into(), q))
    }

    /// From a position and a quaternion w, x, y, z (normalised here).
    pub fn from_pos_quat(pos: [f64; 3], quat: [f64; 4]) -> Pose {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            quat[0], quat[1], quat[2], quat[3],
        ));
        Pose::from_iso(&nalgebra::Isometry3::from_parts(pos.into(), q))
    }

    pub fn from_iso(iso: &nalgebra::Isometry3<f64>) -> Pose {
        let q = iso.rotation.quaternion();
        // q and −q are the same rotation: report the one with w ≥ 0.
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        Pose {
            pos: iso.translation.vector.into(),
            quat: [s * q.w, s * q.i, s * q.j, s * q.k],
        }
    }

    pub fn to_iso(&self) -> nalgebra::Isometry3<f64> {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.quat[0],
            self.quat[1],
            self.quat[2],
            self.quat[3],
        ));
        nalgebra::Isometry3::from_parts(self.pos.into(), q)
    }

    /// This pose expressed in `frame` (both given in the same parent frame).
    pub fn relative_to(&self, frame: &Pose) -> Pose {
        Pose::from_iso(&(frame.to_iso().inverse() * self.to_iso()))
    }
}

impl ArmHandles {
    /// Writes joint torques into the arm's actuator controls (gear 1 motors: ctrl = τ).
    pub fn write_torque(&self, data: &mut crate::mujoco::Data, tau: &[f64; ARM_DOF]) {
        let ctrl = data.ctrl_mut();
        for (a, t) in self.actuators.iter().zip(tau) {
            ctrl[a.index()] = *t;
        }
    }
}
