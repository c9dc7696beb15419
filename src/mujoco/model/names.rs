//! Looking a [`Model`]'s objects up: by name (an unknown name is an error, never a -1), by
//! checked index, and their names.

use std::ffi::{c_int, CStr, CString};

use super::ids::{ActuatorId, BodyId, CameraId, GeomId, JointId, KeyId, SiteId};
use super::Model;
use crate::mujoco::error::{MjError, ObjKind};
use crate::mujoco::sys;

impl Model {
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
    /// `right`, see `scene::cameras`), for [`Camera::Fixed`](crate::mujoco::render::Camera::Fixed).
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

    /// A geom of this model by index, checked.
    pub fn geom_at(&self, index: usize) -> Result<GeomId, MjError> {
        self.check_id(ObjKind::Geom, index).map(|()| GeomId(index))
    }
}
