//! Safe bindings to MuJoCo 2.2.2: the only module of the crate that contains `unsafe`.
//!
//! [`Model`] owns a compiled `mjModel`; [`Data`] owns an `mjData` and borrows its model, so it
//! cannot outlive it. MuJoCo errors, warnings and silent resets come back as [`MjError`].
//! [`render`] draws a `Data` into RGB frames with MuJoCo's OpenGL renderer, headless or into
//! a GLFW [`window`]. [`WithModel`] keeps a value that borrows a model together with a shared
//! handle to it, for owners that cannot name a lifetime. [`mjcf_limits`] caps what a model
//! file may declare before MuJoCo compiles it.

mod data;
mod error;
pub mod mjcf_limits;
mod model;
pub mod render;
mod shared;
#[allow(unsafe_code)]
pub(crate) mod sys;
pub mod window;

pub use data::{Contact, Data};
pub use error::{take_thread_warnings, MjError, ObjKind, Warning};
pub use model::{
    ActuatorId, BodyId, CameraId, GeomId, Integrator, JointId, JointType, KeyId, Model, SiteId,
};
pub use shared::{BorrowsModel, WithModel};

/// The MuJoCo version the bindings were generated for, as `mj_version` reports it (2.2.2).
pub const HEADER_VERSION: i32 = sys::mjVERSION_HEADER as i32;

/// The version of the loaded MuJoCo library (222 for 2.2.2).
pub fn library_version() -> i32 {
    // SAFETY: mj_version has no preconditions and cannot fail.
    unsafe { sys::mj_version() }
}
