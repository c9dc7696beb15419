//! Views of a [`Data`]'s state: the joint-space arrays (positions, velocities, controls,
//! forces, each with its model size) and the world poses of sites, bodies and cameras.

use super::Data;
use crate::mujoco::error::ObjKind;
use crate::mujoco::model::{BodyId, CameraId, SiteId};

impl Data<'_> {
    /// Joint positions (nq).
    pub fn qpos(&self) -> &[f64] {
        self.array(self.raw().qpos, self.model.nq())
    }
    /// Joint positions (nq), writable; call `forward` before reading derived quantities.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qpos, self.model.nq());
        self.array_mut(p, n)
    }
    /// Joint velocities (nv).
    pub fn qvel(&self) -> &[f64] {
        self.array(self.raw().qvel, self.model.nv())
    }
    /// Joint velocities (nv), writable.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qvel, self.model.nv());
        self.array_mut(p, n)
    }
    /// The constraint solver's warm start (nv): with qpos, qvel, ctrl and the applied forces it
    /// makes the next step exactly reproducible (same solver iterations).
    pub fn qacc_warmstart(&self) -> &[f64] {
        self.array(self.raw().qacc_warmstart, self.model.nv())
    }
    /// The solver's warm start (nv), writable, to restore a saved state exactly.
    pub fn qacc_warmstart_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qacc_warmstart, self.model.nv());
        self.array_mut(p, n)
    }
    /// Joint accelerations (nv), from the last forward dynamics.
    pub fn qacc(&self) -> &[f64] {
        self.array(self.raw().qacc, self.model.nv())
    }
    /// Actuator controls (nu).
    pub fn ctrl(&self) -> &[f64] {
        self.array(self.raw().ctrl, self.model.nu())
    }
    /// Actuator controls (nu), writable; read by the next step.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().ctrl, self.model.nu());
        self.array_mut(p, n)
    }
    /// Actuator lengths (nu): the joint or tendon position each actuator acts on, m or rad.
    pub fn actuator_length(&self) -> &[f64] {
        self.array(self.raw().actuator_length, self.model.nu())
    }
    /// Bias forces (nv): gravity, Coriolis and centrifugal, i.e. `mj_rne` at zero acceleration.
    pub fn qfrc_bias(&self) -> &[f64] {
        self.array(self.raw().qfrc_bias, self.model.nv())
    }
    /// Actuator forces in joint space (nv).
    pub fn qfrc_actuator(&self) -> &[f64] {
        self.array(self.raw().qfrc_actuator, self.model.nv())
    }
    /// Constraint forces in joint space (nv): contacts, limits, equalities.
    pub fn qfrc_constraint(&self) -> &[f64] {
        self.array(self.raw().qfrc_constraint, self.model.nv())
    }
    /// Applied generalised forces (nv), user input.
    pub fn qfrc_applied(&self) -> &[f64] {
        self.array(self.raw().qfrc_applied, self.model.nv())
    }
    /// Applied generalised forces (nv), writable; they persist until overwritten.
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qfrc_applied, self.model.nv());
        self.array_mut(p, n)
    }
    /// Applied Cartesian wrenches (nbody × 6: force, then torque, world frame, at each body's
    /// centre of mass), user input.
    pub fn xfrc_applied(&self) -> &[f64] {
        self.array(self.raw().xfrc_applied, 6 * self.model.nbody())
    }
    /// Applied Cartesian wrenches (nbody × 6, as [`Self::xfrc_applied`]), writable; they
    /// persist until overwritten.
    pub fn xfrc_applied_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().xfrc_applied, 6 * self.model.nbody());
        self.array_mut(p, n)
    }

    /// Position of a site in the world frame, m.
    pub fn site_pos(&self, site: SiteId) -> [f64; 3] {
        let s = self.checked(ObjKind::Site, site.index());
        let p = self.array(self.raw().site_xpos, 3 * self.model.nsite());
        [p[3 * s], p[3 * s + 1], p[3 * s + 2]]
    }

    /// Orientation of a site in the world frame, row-major 3×3.
    pub fn site_mat(&self, site: SiteId) -> [f64; 9] {
        let s = self.checked(ObjKind::Site, site.index());
        let m = self.array(self.raw().site_xmat, 9 * self.model.nsite());
        m[9 * s..9 * s + 9].try_into().expect("9 entries")
    }

    /// Position of a body frame in the world frame, m.
    pub fn body_pos(&self, body: BodyId) -> [f64; 3] {
        let b = self.checked(ObjKind::Body, body.index());
        let p = self.array(self.raw().xpos, 3 * self.model.nbody());
        [p[3 * b], p[3 * b + 1], p[3 * b + 2]]
    }

    /// Orientation of a body frame in the world frame, quaternion w, x, y, z.
    pub fn body_quat(&self, body: BodyId) -> [f64; 4] {
        let b = self.checked(ObjKind::Body, body.index());
        let q = self.array(self.raw().xquat, 4 * self.model.nbody());
        [q[4 * b], q[4 * b + 1], q[4 * b + 2], q[4 * b + 3]]
    }

    /// Centre of mass of a body in the world frame, m (`xipos`): where `xfrc_applied` acts.
    pub fn body_com(&self, body: BodyId) -> [f64; 3] {
        let b = self.checked(ObjKind::Body, body.index());
        let p = self.array(self.raw().xipos, 3 * self.model.nbody());
        [p[3 * b], p[3 * b + 1], p[3 * b + 2]]
    }

    /// 6-D velocity [rot; lin] of a body (`cvel`): world axes, about the centre of mass of the
    /// subtree the body belongs to (not about the body's origin).
    pub fn body_cvel(&self, body: BodyId) -> [f64; 6] {
        let b = self.checked(ObjKind::Body, body.index());
        let v = self.array(self.raw().cvel, 6 * self.model.nbody());
        v[6 * b..6 * b + 6].try_into().expect("6 entries")
    }

    /// Position of a camera in the world frame, m (`cam_xpos`, computed by `forward`).
    pub fn camera_pos(&self, camera: CameraId) -> [f64; 3] {
        let c = self.checked(ObjKind::Camera, camera.index());
        let p = self.array(self.raw().cam_xpos, 3 * self.model.ncam());
        [p[3 * c], p[3 * c + 1], p[3 * c + 2]]
    }

    /// Orientation of a camera in the world frame, row-major 3×3 (`cam_xmat`): its columns are
    /// the camera's x (image right), y (image up) and z axes; the camera looks along −z.
    pub fn camera_mat(&self, camera: CameraId) -> [f64; 9] {
        let c = self.checked(ObjKind::Camera, camera.index());
        let m = self.array(self.raw().cam_xmat, 9 * self.model.ncam());
        m[9 * c..9 * c + 9].try_into().expect("9 entries")
    }
}
