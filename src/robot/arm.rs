//! [`ArmHandles`]: the ids of one arm's joints, actuators and sites, looked up by name once so
//! that the control loop never searches by name.

use super::side::Side;
use crate::mujoco::{ActuatorId, BodyId, JointId, Model, ObjKind, SiteId};

/// Joints of one Panda arm.
pub const ARM_DOF: usize = 7;

/// Everything the controller needs to address one arm in a [`Model`].
#[derive(Debug, Clone, PartialEq)]
pub struct ArmHandles {
    /// Which arm; its name prefix selects the model's objects.
    pub side: Side,
    /// Joints 1–7, base to flange.
    pub joints: [JointId; ARM_DOF],
    /// qpos address of each joint (hinges: one coordinate each).
    pub qpos_adr: [usize; ARM_DOF],
    /// qvel / dof address of each joint.
    pub dof_adr: [usize; ARM_DOF],
    /// Torque motors 1–7, one per joint, in joint order.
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

impl ArmHandles {
    /// Writes joint torques into the arm's actuator controls (gear 1 motors: ctrl = τ).
    pub fn write_torque(&self, data: &mut crate::mujoco::Data, tau: &[f64; ARM_DOF]) {
        let ctrl = data.ctrl_mut();
        for (a, t) in self.actuators.iter().zip(tau) {
            ctrl[a.index()] = *t;
        }
    }
}
