//! What a person sees of the scene and what the experimenter does to it, shared by
//! [`Session`](super::Session) and [`Stepper`](super::Stepper): the object they follow, which
//! arm each body belongs to, the hands, the object and the touches as an [`Observation`], an
//! object put down by hand, and an arm held where it is.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::cycle::Cycle;
use super::params::{SessionError, SessionParams};
use crate::mujoco::{BodyId, MjError, Model};
use crate::robot::{Plant, Side};
use crate::teacher::{HandView, ObjectView, Observation};

/// The object a session follows: its body, its free joint's addresses and its half-sizes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Followed {
    pub(super) body: BodyId,
    /// qpos and qvel addresses of its free joint, if it has one.
    pub(super) free: Option<(usize, usize)>,
    pub(super) half: [f64; 3],
}

/// The object named `name` in `model`: its body, its free joint and its box's half-sizes.
pub(super) fn follow(model: &Model, name: &str) -> Result<Followed, SessionError> {
    let missing = || SessionError::NoObject {
        name: name.to_owned(),
    };
    let body = model.body(name).map_err(|_| missing())?;
    let free = model
        .names(crate::mujoco::ObjKind::Joint)
        .into_iter()
        .filter_map(|(_, n)| model.joint(n).ok())
        .find(|&j| {
            model.joint_body(j) == body && model.joint_type(j) == crate::mujoco::JointType::Free
        })
        .map(|j| (model.joint_qpos_adr(j), model.joint_dof_adr(j)));
    let half = model
        .geom(&format!("{name}_geom"))
        .map(|g| model.geom_size(g))
        .unwrap_or([0.0; 3]);
    Ok(Followed { body, free, half })
}

/// Per body of `model`: the arm (index into `sides`) it belongs to, by its name's prefix.
pub(super) fn body_arms(model: &Model, sides: &[Side]) -> Vec<Option<usize>> {
    (0..model.nbody())
        .map(|b| {
            let name = model.name(crate::mujoco::ObjKind::Body, b).unwrap_or("");
            sides.iter().position(|s| name.starts_with(s.prefix()))
        })
        .collect()
}

/// Fills `obs` with what a person sees at time `t` (s): each hand's pose and velocity, the
/// followed object's pose, velocity and size, and which hands touch it (`body_arm` from
/// [`body_arms`]). What the hands feel and the safety reflex are the caller's.
pub(super) fn see(
    plant: &Plant,
    object: Option<Followed>,
    body_arm: &[Option<usize>],
    t: f64,
    obs: &mut Observation,
) {
    obs.t_s = t;
    for (i, s) in plant.states().iter().enumerate() {
        obs.hands[i] = HandView {
            pos: s.pos,
            rot: s.rot,
            vel: s.twist.fixed_rows::<3>(0).into_owned(),
            omega: s.twist.fixed_rows::<3>(3).into_owned(),
        };
        obs.touching[i] = false;
    }
    obs.object = object.map(|o| {
        let q = plant.data.body_quat(o.body);
        let v = plant.data.body_cvel(o.body);
        ObjectView {
            pos: Vector3::from(plant.data.body_pos(o.body)),
            rot: UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
            // cvel is [rotation; translation] at the subtree's centre of mass.
            vel: Vector3::new(v[3], v[4], v[5]),
            half: o.half,
        }
    });
    if let Some(o) = object {
        let model = plant.data.model();
        for c in plant.data.contacts() {
            let (g1, g2) = c.geoms();
            let (b1, b2) = (model.geom_body(g1), model.geom_body(g2));
            let other = match (b1 == o.body, b2 == o.body) {
                (true, _) => b2,
                (_, true) => b1,
                _ => continue,
            };
            if let Some(Some(arm)) = body_arm.get(other.index()) {
                obs.touching[*arm] = true;
            }
        }
    }
}

/// Puts the followed object (if it has a free joint) at `pos` (world, m), upright, turned by
/// `yaw` rad about z, at rest, as the experimenter's hand does, and refreshes the arm states.
/// Returns whether it moved anything.
pub(super) fn place(
    plant: &mut Plant,
    object: Option<Followed>,
    pos: Vector3<f64>,
    yaw: f64,
) -> Result<bool, MjError> {
    let Some(Followed {
        free: Some((qa, va)),
        ..
    }) = object
    else {
        return Ok(false);
    };
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
    let qpos = plant.data.qpos_mut();
    qpos[qa..qa + 3].copy_from_slice(pos.as_slice());
    qpos[qa + 3..qa + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
    plant.data.qvel_mut()[va..va + 6].fill(0.0);
    plant.refresh()?;
    Ok(true)
}

/// A world pose an arm is sent to: position (m) and orientation.
pub(super) type Target = (Vector3<f64>, UnitQuaternion<f64>);

/// Sends every arm of `cycle` to its target as an approach does (None or missing: hold where
/// it is), each with the nominal stiffness of `params` and its nullspace at its posture now,
/// uncoupled.
pub(super) fn aim(cycle: &mut Cycle, params: &SessionParams, targets: &[Option<Target>]) {
    for i in 0..cycle.states().len() {
        let s = &cycle.states()[i];
        let mut command = params.hold_command(cycle.q(i), s.pos, s.rot);
        if let Some(Some((pos, rot))) = targets.get(i) {
            command.goal_pos = *pos;
            command.goal_rot = *rot;
        }
        *cycle.command_mut(i) = command;
    }
    cycle.set_coupling(None);
}

/// Whether every arm of `cycle` is within the approach tolerance of its goal (position, and
/// the finish tolerance in angle) and at rest.
pub(super) fn at_goals(cycle: &Cycle, params: &SessionParams) -> bool {
    (0..cycle.states().len()).all(|i| {
        let s = &cycle.states()[i];
        let c = cycle.command(i);
        (s.pos - c.goal_pos).norm() < params.approach_tolerance_m
            && s.rot.angle_to(&c.goal_rot) < params.finish_tolerance_rad
            && s.twist.norm() < 0.02
    })
}
