//! Named handles to the arms of a scene, resolved once from their names.

mod arm;

pub use arm::{ArmHandles, Pose, ARM_DOF};
