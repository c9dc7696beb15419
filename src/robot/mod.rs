//! The robot seen from the controller: named arm handles resolved once, and per-step arm state
//! (pose, Jacobian, mass matrix, Cartesian inertia) read from MuJoCo without allocation.

mod arm;
mod sim;
mod state;

pub use arm::{ArmHandles, MissingArmPart, Pose, ARM_DOF};
pub use sim::{Robot, RobotError};
pub use state::{
    damped_inverse, derive_inertias, ArmState, Matrix6x7, Matrix7, Matrix7x6, StateReader, Vector7,
    LAMBDA_DAMPING,
};
