//! Typed handles of a model's objects (bodies, joints, geoms, sites, actuators, keyframes,
//! cameras), and the integrator and joint types MuJoCo's codes stand for.

use crate::mujoco::error::ObjKind;

macro_rules! typed_id {
    ($(#[$doc:meta])* $name:ident, $kind:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(super) usize);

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
    /// A body of a [`Model`](super::Model), checked against it when created.
    BodyId,
    ObjKind::Body
);
typed_id!(
    /// A joint of a [`Model`](super::Model).
    JointId,
    ObjKind::Joint
);
typed_id!(
    /// A geom of a [`Model`](super::Model).
    GeomId,
    ObjKind::Geom
);
typed_id!(
    /// A site of a [`Model`](super::Model).
    SiteId,
    ObjKind::Site
);
typed_id!(
    /// An actuator of a [`Model`](super::Model).
    ActuatorId,
    ObjKind::Actuator
);
typed_id!(
    /// A keyframe of a [`Model`](super::Model).
    KeyId,
    ObjKind::Key
);
typed_id!(
    /// A camera of a [`Model`](super::Model) (`<camera name=...>`).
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
