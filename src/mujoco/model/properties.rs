//! What a compiled [`Model`] says of its objects: the tree of degrees of freedom and the
//! layout of the sparse mass matrix, the simulation options, and joints', actuators',
//! bodies', sites', geoms' and cameras' compiled values.

use super::ids::{ActuatorId, BodyId, CameraId, GeomId, Integrator, JointId, JointType, SiteId};
use super::Model;
use crate::mujoco::error::{MjError, ObjKind};
use crate::mujoco::sys;

impl Model {
    /// The dof that `dof` hangs from in the kinematic tree (`dof_parentid`), or `None` for a
    /// dof of a body attached to the world. MuJoCo numbers dofs depth-first, so the parent's
    /// index is always the smaller. Panics if `dof` is not below nv (dof addresses come from
    /// [`Model::joint_dof_adr`]).
    pub fn dof_parent(&self, dof: usize) -> Option<usize> {
        let parent = self.array(self.raw().dof_parentid, self.nv(), dof, 1)[0];
        usize::try_from(parent).ok()
    }

    /// Where row `dof` of the sparse mass matrix starts (`dof_Madr`). Panics if `dof` is not
    /// below nv.
    pub fn dof_mass_adr(&self, dof: usize) -> usize {
        self.array(self.raw().dof_Madr, self.nv(), dof, 1)[0] as usize
    }

    /// Where M\[i, j\] is kept in the sparse mass matrix
    /// ([`Data::mass_sparse`]), or `None` if it is structurally zero
    /// (neither dof is an ancestor of the other, so no body is moved by both) or an index is
    /// not below nv. MuJoCo stores row i from `dof_Madr[i]` as M\[i, i\], M\[i, parent(i)\],
    /// M\[i, parent(parent(i))\], … up the `dof_parentid` chain (the lower triangle along each
    /// chain; M is symmetric), which is what `mj_fullM` copies into the dense matrix.
    ///
    /// [`Data::mass_sparse`]: crate::mujoco::Data::mass_sparse
    pub fn mass_sparse_index(&self, i: usize, j: usize) -> Option<usize> {
        let nv = self.nv();
        if i >= nv || j >= nv {
            return None;
        }
        // The descendant has the larger index; walk from it towards the root.
        let (row, col) = (i.max(j), i.min(j));
        let mut dof = Some(row);
        let mut offset = 0;
        while let Some(k) = dof {
            if k == col {
                return Some(self.dof_mass_adr(row) + offset);
            }
            if k < col {
                return None;
            }
            dof = self.dof_parent(k);
            offset += 1;
        }
        None
    }

    /// Simulation time step, s.
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }

    /// Sets the time step, s. Takes `&mut self`: changing options while other threads step the
    /// same model would be a data race, so make a separate model for each variant.
    pub fn set_timestep(&mut self, dt: f64) -> Result<(), MjError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MjError::InvalidInput(format!(
                "timestep must be a positive finite number of seconds, got {dt}"
            )));
        }
        self.raw_mut().opt.timestep = dt;
        Ok(())
    }

    /// Gravity vector in the world frame, m/s².
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// The integrator the model selects.
    pub fn integrator(&self) -> Integrator {
        match self.raw().opt.integrator as u32 {
            sys::mjINT_EULER => Integrator::Euler,
            sys::mjINT_RK4 => Integrator::Rk4,
            _ => Integrator::Implicit,
        }
    }

    /// Type of a joint.
    pub fn joint_type(&self, joint: JointId) -> JointType {
        let j = self.id_in(ObjKind::Joint, joint.0);
        match self.array(self.raw().jnt_type, self.njnt(), j, 1)[0] as u32 {
            sys::mjJNT_FREE => JointType::Free,
            sys::mjJNT_BALL => JointType::Ball,
            sys::mjJNT_SLIDE => JointType::Slide,
            _ => JointType::Hinge,
        }
    }

    /// Address of a joint's first coordinate in qpos.
    pub fn joint_qpos_adr(&self, joint: JointId) -> usize {
        let j = self.id_in(ObjKind::Joint, joint.0);
        self.array(self.raw().jnt_qposadr, self.njnt(), j, 1)[0] as usize
    }

    /// Address of a joint's first degree of freedom in qvel.
    pub fn joint_dof_adr(&self, joint: JointId) -> usize {
        let j = self.id_in(ObjKind::Joint, joint.0);
        self.array(self.raw().jnt_dofadr, self.njnt(), j, 1)[0] as usize
    }

    /// The body a joint moves.
    pub fn joint_body(&self, joint: JointId) -> BodyId {
        let j = self.id_in(ObjKind::Joint, joint.0);
        BodyId(self.array(self.raw().jnt_bodyid, self.njnt(), j, 1)[0] as usize)
    }

    /// A joint's range [min, max] (rad or m), or `None` if it is unlimited.
    pub fn joint_range(&self, joint: JointId) -> Option<[f64; 2]> {
        let j = self.id_in(ObjKind::Joint, joint.0);
        let limited = self.array(self.raw().jnt_limited, self.njnt(), j, 1)[0] != 0;
        let r = self.array(self.raw().jnt_range, 2 * self.njnt(), 2 * j, 2);
        limited.then(|| [r[0], r[1]])
    }

    /// An actuator's control range, or `None` if it is unlimited.
    pub fn actuator_ctrl_range(&self, actuator: ActuatorId) -> Option<[f64; 2]> {
        let a = self.id_in(ObjKind::Actuator, actuator.0);
        let limited = self.array(self.raw().actuator_ctrllimited, self.nu(), a, 1)[0] != 0;
        let r = self.array(self.raw().actuator_ctrlrange, 2 * self.nu(), 2 * a, 2);
        limited.then(|| [r[0], r[1]])
    }

    /// The joint an actuator drives, if its transmission is a joint.
    pub fn actuator_joint(&self, actuator: ActuatorId) -> Option<JointId> {
        let a = self.id_in(ObjKind::Actuator, actuator.0);
        let trn_type = self.array(self.raw().actuator_trntype, self.nu(), a, 1)[0] as u32;
        let target = self.array(self.raw().actuator_trnid, 2 * self.nu(), 2 * a, 1)[0];
        (trn_type == sys::mjTRN_JOINT && target >= 0).then_some(JointId(target as usize))
    }

    /// Gear ratio of an actuator (first component).
    pub fn actuator_gear(&self, actuator: ActuatorId) -> f64 {
        let a = self.id_in(ObjKind::Actuator, actuator.0);
        self.array(self.raw().actuator_gear, 6 * self.nu(), 6 * a, 1)[0]
    }

    /// Mass of a body, kg.
    pub fn body_mass(&self, body: BodyId) -> f64 {
        let b = self.id_in(ObjKind::Body, body.0);
        self.array(self.raw().body_mass, self.nbody(), b, 1)[0]
    }

    /// Parent of a body (the world body is its own parent).
    pub fn body_parent(&self, body: BodyId) -> BodyId {
        let b = self.id_in(ObjKind::Body, body.0);
        BodyId(self.array(self.raw().body_parentid, self.nbody(), b, 1)[0] as usize)
    }

    /// Position of a body in its parent's frame, m (the compiled `body_pos`).
    pub fn body_pos(&self, body: BodyId) -> [f64; 3] {
        let b = self.id_in(ObjKind::Body, body.0);
        let p = self.array(self.raw().body_pos, 3 * self.nbody(), 3 * b, 3);
        [p[0], p[1], p[2]]
    }

    /// Orientation of a body in its parent's frame, quaternion w, x, y, z.
    pub fn body_quat(&self, body: BodyId) -> [f64; 4] {
        let b = self.id_in(ObjKind::Body, body.0);
        let q = self.array(self.raw().body_quat, 4 * self.nbody(), 4 * b, 4);
        [q[0], q[1], q[2], q[3]]
    }

    /// The body a site is attached to.
    pub fn site_body(&self, site: SiteId) -> BodyId {
        let s = self.id_in(ObjKind::Site, site.0);
        BodyId(self.array(self.raw().site_bodyid, self.nsite(), s, 1)[0] as usize)
    }

    /// The body a geom is attached to.
    pub fn geom_body(&self, geom: GeomId) -> BodyId {
        let g = self.id_in(ObjKind::Geom, geom.0);
        BodyId(self.array(self.raw().geom_bodyid, self.ngeom(), g, 1)[0] as usize)
    }

    /// A geom's size parameters (`geom_size`): half-sizes for a box, m.
    pub fn geom_size(&self, geom: GeomId) -> [f64; 3] {
        let g = self.id_in(ObjKind::Geom, geom.0);
        let v = self.array(self.raw().geom_size, 3 * self.ngeom(), 3 * g, 3);
        [v[0], v[1], v[2]]
    }

    /// The spring constant of MuJoCo's mouse perturbation of `body` in translation, N/m:
    /// `visual/map/stiffness` times the body's mass as seen at `qpos0` (1 / `body_invweight0`),
    /// as `mjv_applyPerturbForce` of MuJoCo 2.2.2 computes it (the critically damped spring
    /// pulls the centre of mass).
    pub fn perturbation_stiffness(&self, body: BodyId) -> f64 {
        let b = self.id_in(ObjKind::Body, body.0);
        let inv = self.array(self.raw().body_invweight0, 2 * self.nbody(), 2 * b, 1)[0];
        f64::from(self.visual().map.stiffness) / inv.max(sys::mjMINVAL)
    }

    /// Vertical field of view of a camera, degrees (`cam_fovy`): the full angle between the
    /// top and bottom edges of the image.
    pub fn camera_fovy(&self, camera: CameraId) -> f64 {
        let c = self.id_in(ObjKind::Camera, camera.0);
        self.array(self.raw().cam_fovy, self.ncam(), c, 1)[0]
    }
}
