//! [`Model`]: an owned, compiled `mjModel`, loaded from a file or from an XML string.

use std::ffi::{c_char, c_int, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

use super::error::{guarded, init, MjError, ObjKind};
use super::mjcf_limits;
use super::sys;

/// Size of the buffer MuJoCo writes load errors into; its messages are one or two lines.
const LOAD_ERROR_CAPACITY: usize = 1024;

/// File name under which an XML string is placed in the virtual file system.
const VFS_FILE_NAME: &str = "model.xml";

macro_rules! typed_id {
    ($(#[$doc:meta])* $name:ident, $kind:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(usize);

        impl $name {
            /// The object kind this id refers to.
            pub const KIND: ObjKind = $kind;

            /// The raw index into the model's arrays.
            pub fn index(self) -> usize {
                self.0
            }

            /// Wraps an index MuJoCo itself produced for this model.
            #[allow(dead_code)]
            pub(crate) fn new_unchecked(index: usize) -> Self {
                $name(index)
            }
        }
    };
}

typed_id!(
    /// A body of a [`Model`], checked against it when created.
    BodyId,
    ObjKind::Body
);
typed_id!(
    /// A joint of a [`Model`].
    JointId,
    ObjKind::Joint
);
typed_id!(
    /// A geom of a [`Model`].
    GeomId,
    ObjKind::Geom
);
typed_id!(
    /// A site of a [`Model`].
    SiteId,
    ObjKind::Site
);
typed_id!(
    /// An actuator of a [`Model`].
    ActuatorId,
    ObjKind::Actuator
);
typed_id!(
    /// A keyframe of a [`Model`].
    KeyId,
    ObjKind::Key
);
typed_id!(
    /// A camera of a [`Model`] (`<camera name=...>`).
    CameraId,
    ObjKind::Camera
);

/// Numerical integrator (`mjtIntegrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// `mjINT_EULER`: semi-implicit Euler, MuJoCo's default.
    Euler,
    /// `mjINT_RK4`: fourth-order Runge-Kutta.
    Rk4,
    /// `mjINT_IMPLICIT`: implicit in velocity.
    Implicit,
}

impl std::fmt::Display for Integrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Integrator::Euler => "Euler",
            Integrator::Rk4 => "RK4",
            Integrator::Implicit => "implicit",
        })
    }
}

/// Joint type (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// `mjJNT_FREE`: six degrees of freedom, qpos is position then quaternion (w, x, y, z).
    Free,
    /// `mjJNT_BALL`: three rotational degrees of freedom, qpos is a quaternion (w, x, y, z).
    Ball,
    /// `mjJNT_SLIDE`: one translational degree of freedom, m.
    Slide,
    /// `mjJNT_HINGE`: one rotational degree of freedom, rad.
    Hinge,
}

/// A compiled MuJoCo model. Immutable once loaded except through `&mut self` setters.
pub struct Model {
    raw: NonNull<sys::mjModel>,
    load_warnings: Vec<String>,
}

// SAFETY: an mjModel is a self-contained block of memory owned by this value. MuJoCo's
// functions take it as `const mjModel*` and never write to it, so sharing `&Model` between
// threads only ever reads it; every write goes through `&mut self`, which Rust makes exclusive.
// Nothing in it refers to the thread that created it.
unsafe impl Send for Model {}
// SAFETY: see `Send` above: `&Model` gives read-only access, and MuJoCo never mutates a model
// through the const pointers it receives (checked: parallel stepping of two Data from one Model
// is bit-identical to serial stepping, tests/mujoco_threads.rs).
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `raw` came from mj_loadXML and is freed exactly once, here. No `Data` can
        // outlive the model, as `Data<'m>` borrows it.
        unsafe { sys::mj_deleteModel(self.raw.as_ptr()) };
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .field("nbody", &self.nbody())
            .finish()
    }
}

impl Model {
    /// Loads and compiles an MJCF (or URDF) file. Included files and assets are resolved
    /// relative to it. On failure the error carries MuJoCo's message with the line number.
    ///
    /// Before MuJoCo sees it, the file (at most [`mjcf_limits::MAX_MODEL_BYTES`], UTF-8) and
    /// its includes are scanned and refused ([`MjError::Load`]) if they declare more than the
    /// caps of [`mjcf_limits`]: bodies, degrees of freedom, geoms, height-field and texture
    /// sizes, asset file sizes and the allocation sizes of `<size>`.
    pub fn from_xml_file(path: impl AsRef<Path>) -> Result<Model, MjError> {
        init()?;
        let path = path.as_ref();
        let source_name = path.display().to_string();
        let text = path.to_str().ok_or_else(|| {
            MjError::InvalidInput(format!("the path {source_name} is not valid UTF-8"))
        })?;
        let c_path = CString::new(text).map_err(|_| {
            MjError::InvalidInput(format!("the path {source_name:?} contains a NUL byte"))
        })?;
        // MuJoCo's own message for a missing file is terse; say plainly what is wrong.
        if !path.is_file() {
            return Err(MjError::Load {
                source_name,
                message: "no such file".to_owned(),
            });
        }
        // What the model declares is checked before MuJoCo allocates it (mjcf_limits).
        let refuse = |message: String| MjError::Load {
            source_name: source_name.clone(),
            message,
        };
        let text =
            mjcf_limits::read_model_file(path, mjcf_limits::MAX_MODEL_BYTES).map_err(refuse)?;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        mjcf_limits::check(&text, dir).map_err(refuse)?;
        Self::load(&c_path, None, source_name)
    }

    /// Compiles a model from MJCF text. MuJoCo 2.2.2 has no string loader, so the text is put
    /// into a virtual file system under a fixed name and loaded from there; `<include>` and
    /// asset files therefore cannot be resolved from disk. The text is checked against the
    /// caps of [`mjcf_limits`] first, as in [`Model::from_xml_file`].
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        init()?;
        let refuse = |message: String| MjError::Load {
            source_name: "<xml string>".to_owned(),
            message,
        };
        if xml.is_empty() {
            return Err(refuse("the XML text is empty".to_owned()));
        }
        if xml.len() as u64 > mjcf_limits::MAX_MODEL_BYTES {
            return Err(refuse(format!(
                "{} bytes, more than the {} a model may have",
                xml.len(),
                mjcf_limits::MAX_MODEL_BYTES
            )));
        }
        mjcf_limits::check(xml, Path::new(".")).map_err(refuse)?;
        let vfs = Vfs::with_file(VFS_FILE_NAME, xml.as_bytes())?;
        let name = CString::new(VFS_FILE_NAME).expect("constant has no NUL");
        Self::load(&name, Some(&vfs), "<xml string>".to_owned())
    }

    fn load(c_path: &CStr, vfs: Option<&Vfs>, source_name: String) -> Result<Model, MjError> {
        let mut error = vec![0 as c_char; LOAD_ERROR_CAPACITY];
        let vfs_ptr = vfs.map_or(std::ptr::null(), |v| v.as_ptr());
        let raw = guarded(|| {
            // SAFETY: the path is NUL-terminated, the VFS (if any) is initialised and outlives
            // the call, and `error` has the length we pass.
            unsafe {
                sys::mj_loadXML(
                    c_path.as_ptr(),
                    vfs_ptr,
                    error.as_mut_ptr(),
                    LOAD_ERROR_CAPACITY as c_int,
                )
            }
        })?;
        // SAFETY: MuJoCo NUL-terminates the message within the buffer (it is zero-filled).
        let message = unsafe { CStr::from_ptr(error.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_owned();
        match NonNull::new(raw) {
            Some(raw) => Ok(Model {
                raw,
                // A non-empty message on success is a compiler warning.
                load_warnings: if message.is_empty() {
                    Vec::new()
                } else {
                    vec![message]
                },
            }),
            None => Err(MjError::Load {
                source_name,
                message: if message.is_empty() {
                    "unknown error".to_owned()
                } else {
                    message
                },
            }),
        }
    }

    pub(crate) fn as_ptr(&self) -> *const sys::mjModel {
        self.raw.as_ptr()
    }

    fn raw(&self) -> &sys::mjModel {
        // SAFETY: `raw` is a valid model for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut sys::mjModel {
        // SAFETY: as `raw`, and `&mut self` makes the access exclusive.
        unsafe { self.raw.as_mut() }
    }

    /// Warnings the compiler raised while loading.
    pub fn load_warnings(&self) -> &[String] {
        &self.load_warnings
    }

    /// Number of generalised coordinates.
    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    /// Number of actuators (controls).
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Number of bodies, the world body included.
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        self.raw().nsite as usize
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        self.raw().nkey as usize
    }
    /// Number of cameras defined in the model.
    pub fn ncam(&self) -> usize {
        self.raw().ncam as usize
    }
    /// Size of the data stack, in mjtNum.
    pub fn nstack(&self) -> usize {
        self.raw().nstack as usize
    }

    /// Number of entries of the sparse joint-space mass matrix (`nM`), the length of
    /// [`Data::mass_sparse`](super::Data::mass_sparse).
    pub fn nm(&self) -> usize {
        self.raw().nM as usize
    }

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
    /// ([`Data::mass_sparse`](super::Data::mass_sparse)), or `None` if it is structurally zero
    /// (neither dof is an ancestor of the other, so no body is moved by both) or an index is
    /// not below nv. MuJoCo stores row i from `dof_Madr[i]` as M\[i, i\], M\[i, parent(i)\],
    /// M\[i, parent(parent(i))\], … up the `dof_parentid` chain (the lower triangle along each
    /// chain; M is symmetric), which is what `mj_fullM` copies into the dense matrix.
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

    fn count(&self, kind: ObjKind) -> usize {
        match kind {
            ObjKind::Body => self.nbody(),
            ObjKind::Joint => self.njnt(),
            ObjKind::Geom => self.ngeom(),
            ObjKind::Site => self.nsite(),
            ObjKind::Actuator => self.nu(),
            ObjKind::Key => self.nkey(),
            ObjKind::Camera => self.ncam(),
        }
    }

    /// Looks a name up; an unknown name is an error, never a -1.
    fn id(&self, kind: ObjKind, name: &str) -> Result<usize, MjError> {
        let unknown = || MjError::UnknownName {
            kind,
            name: name.to_owned(),
        };
        let c_name = CString::new(name).map_err(|_| unknown())?;
        // SAFETY: the model is valid and the name NUL-terminated; mj_name2id only reads.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), kind.raw(), c_name.as_ptr()) };
        usize::try_from(id).map_err(|_| unknown())
    }

    /// Checks that `id` indexes an object of `kind` in this model.
    pub(crate) fn check_id(&self, kind: ObjKind, id: usize) -> Result<(), MjError> {
        let count = self.count(kind);
        if id < count {
            Ok(())
        } else {
            Err(MjError::BadId { kind, id, count })
        }
    }

    /// The name of object `id` of `kind`, if it has one.
    pub fn name(&self, kind: ObjKind, id: usize) -> Option<&str> {
        self.check_id(kind, id).ok()?;
        // SAFETY: the id is in range; mj_id2name returns NULL or a pointer into the model's
        // name buffer, which lives as long as `self`.
        let ptr = unsafe { sys::mj_id2name(self.as_ptr(), kind.raw(), id as c_int) };
        if ptr.is_null() {
            return None;
        }
        // SAFETY: non-NULL names are NUL-terminated strings inside the model.
        let name = unsafe { CStr::from_ptr(ptr) }.to_str().ok()?;
        (!name.is_empty()).then_some(name)
    }

    /// All named objects of `kind`, as (id, name), in id order.
    pub fn names(&self, kind: ObjKind) -> Vec<(usize, &str)> {
        (0..self.count(kind))
            .filter_map(|id| self.name(kind, id).map(|n| (id, n)))
            .collect()
    }

    /// The body named `name`.
    pub fn body(&self, name: &str) -> Result<BodyId, MjError> {
        self.id(ObjKind::Body, name).map(BodyId)
    }
    /// The joint named `name`.
    pub fn joint(&self, name: &str) -> Result<JointId, MjError> {
        self.id(ObjKind::Joint, name).map(JointId)
    }
    /// The geom named `name`.
    pub fn geom(&self, name: &str) -> Result<GeomId, MjError> {
        self.id(ObjKind::Geom, name).map(GeomId)
    }
    /// The site named `name`.
    pub fn site(&self, name: &str) -> Result<SiteId, MjError> {
        self.id(ObjKind::Site, name).map(SiteId)
    }
    /// The actuator named `name`.
    pub fn actuator(&self, name: &str) -> Result<ActuatorId, MjError> {
        self.id(ObjKind::Actuator, name).map(ActuatorId)
    }
    /// The keyframe named `name`.
    pub fn key(&self, name: &str) -> Result<KeyId, MjError> {
        self.id(ObjKind::Key, name).map(KeyId)
    }
    /// The camera named `name` (the generated scenes have `front`, `top`, `side`, `left` and
    /// `right`, see `scene::cameras`), for [`Camera::Fixed`](super::render::Camera::Fixed).
    pub fn camera(&self, name: &str) -> Result<CameraId, MjError> {
        self.id(ObjKind::Camera, name).map(CameraId)
    }

    /// The keyframe with index `index`, checked.
    pub fn key_at(&self, index: usize) -> Result<KeyId, MjError> {
        self.check_id(ObjKind::Key, index).map(|()| KeyId(index))
    }

    /// The joint with index `index`, checked (e.g. to walk every joint of a scene).
    pub fn joint_at(&self, index: usize) -> Result<JointId, MjError> {
        self.check_id(ObjKind::Joint, index)
            .map(|()| JointId(index))
    }

    /// The body with index `index`, checked.
    pub fn body_at(&self, index: usize) -> Result<BodyId, MjError> {
        self.check_id(ObjKind::Body, index).map(|()| BodyId(index))
    }

    /// Reads `len` values starting at `start` from a model array of `total` entries.
    fn array<T: Copy>(&self, ptr: *const T, total: usize, start: usize, len: usize) -> &[T] {
        assert!(start + len <= total, "model array index out of range");
        // SAFETY: `ptr` is one of the model's arrays with `total` entries (callers pass the
        // matching size field), and the range was checked above.
        unsafe { std::slice::from_raw_parts(ptr.add(start), len) }
    }

    fn id_in(&self, kind: ObjKind, id: usize) -> usize {
        // Typed ids are created only by this model's look-ups, but one from another model could
        // be passed: reading out of bounds is never acceptable, so check every time.
        if let Err(e) = self.check_id(kind, id) {
            panic!("{e}: an id from another model was used");
        }
        id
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

    /// A geom of this model by index, checked.
    pub fn geom_at(&self, index: usize) -> Result<GeomId, MjError> {
        self.check_id(ObjKind::Geom, index).map(|()| GeomId(index))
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

    /// A separate copy of this model (`mj_copyModel`), e.g. to change visual settings for one
    /// renderer without touching the model that simulations share.
    pub(crate) fn try_clone(&self) -> Result<Model, MjError> {
        // SAFETY: the source is a valid model; with a NULL destination MuJoCo allocates a new
        // model (raising mju_error, caught, if it cannot).
        let raw = guarded(|| unsafe { sys::mj_copyModel(std::ptr::null_mut(), self.as_ptr()) })?;
        let raw = NonNull::new(raw).ok_or_else(|| MjError::Engine {
            message: "mj_copyModel returned no model (out of memory?)".to_owned(),
        })?;
        Ok(Model {
            raw,
            load_warnings: self.load_warnings.clone(),
        })
    }

    /// The visual settings (`<visual>`): read by the renderer when it builds its GPU resources.
    pub(crate) fn visual(&self) -> &sys::mjVisual {
        &self.raw().vis
    }

    /// Mutable visual settings; `&mut self`, so only a model nobody else uses can be changed.
    pub(crate) fn visual_mut(&mut self) -> &mut sys::mjVisual {
        &mut self.raw_mut().vis
    }
}

/// An owned, heap-allocated MuJoCo virtual file system. `mjVFS` is 2 MB, too big for a
/// thread's stack, so it is allocated zeroed on the heap.
struct Vfs {
    raw: Box<sys::mjVFS>,
}

impl Vfs {
    fn with_file(name: &str, contents: &[u8]) -> Result<Vfs, MjError> {
        // SAFETY: mjVFS is plain C data (counts, names, pointers) for which all-zero is the
        // empty state; mj_defaultVFS below sets it up properly anyway.
        let mut raw: Box<sys::mjVFS> = unsafe { Box::new_zeroed().assume_init() };
        // SAFETY: `raw` points at writable memory of the right size.
        unsafe { sys::mj_defaultVFS(raw.as_mut()) };
        let mut vfs = Vfs { raw };
        let c_name = CString::new(name).expect("VFS names are constants without NUL");
        let size = c_int::try_from(contents.len()).map_err(|_| {
            MjError::InvalidInput(format!("XML text of {} bytes is too large", contents.len()))
        })?;
        // MuJoCo raises mju_error (not a status) for a size of 0, which must not unwind past
        // `guarded`: the caller refuses empty text first, this catches what else it raises.
        let raw_vfs = vfs.raw.as_mut();
        // SAFETY: the VFS is initialised; MuJoCo allocates `size` bytes for the file.
        let status =
            guarded(|| unsafe { sys::mj_makeEmptyFileVFS(raw_vfs, c_name.as_ptr(), size) })?;
        if status != 0 {
            return Err(MjError::InvalidInput(format!(
                "cannot create the in-memory file (MuJoCo status {status})"
            )));
        }
        // SAFETY: the file was just created, so the look-up finds it.
        let index = unsafe { sys::mj_findFileVFS(vfs.raw.as_ref(), c_name.as_ptr()) };
        let index = usize::try_from(index)
            .map_err(|_| MjError::InvalidInput("in-memory file vanished".to_owned()))?;
        let dest = vfs.raw.filedata[index] as *mut u8;
        // SAFETY: MuJoCo allocated `filesize[index] == contents.len()` bytes at `dest`, which
        // cannot overlap our slice.
        unsafe { std::ptr::copy_nonoverlapping(contents.as_ptr(), dest, contents.len()) };
        Ok(vfs)
    }

    fn as_ptr(&self) -> *const sys::mjVFS {
        self.raw.as_ref()
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the file buffers MuJoCo allocated; the model does not reference them.
        unsafe { sys::mj_deleteVFS(self.raw.as_mut()) };
    }
}
