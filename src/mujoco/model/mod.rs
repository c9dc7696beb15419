//! [`Model`]: an owned, compiled `mjModel`, loaded from a file or from an XML string.
//!
//! One job per file: this one owns the `mjModel` (its memory, its sizes and the checked views
//! of its arrays); `ids` holds the typed handles of its objects, `load` compiles a model from
//! a file or a string (after the caps of [`mjcf_limits`](super::mjcf_limits)), `names` looks
//! objects up by name and index, and `properties` reads what the compiled model says of them.

mod ids;
mod load;
mod names;
mod properties;

pub use ids::{
    ActuatorId, BodyId, CameraId, GeomId, Integrator, JointId, JointType, KeyId, SiteId,
};

use std::ptr::NonNull;

use super::error::{MjError, ObjKind};
use super::sys;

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

    /// Checks that `id` indexes an object of `kind` in this model.
    pub(crate) fn check_id(&self, kind: ObjKind, id: usize) -> Result<(), MjError> {
        let count = self.count(kind);
        if id < count {
            Ok(())
        } else {
            Err(MjError::BadId { kind, id, count })
        }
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

    /// The visual settings (`<visual>`): read by the renderer when it builds its GPU resources.
    pub(crate) fn visual(&self) -> &sys::mjVisual {
        &self.raw().vis
    }

    /// Mutable visual settings; `&mut self`, so only a model nobody else uses can be changed.
    pub(crate) fn visual_mut(&mut self) -> &mut sys::mjVisual {
        &mut self.raw_mut().vis
    }
}
