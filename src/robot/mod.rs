//! The robot, second floor: which arm ([`Side`]), the Panda's published parameters
//! ([`panda`]), the arm handles resolved by name once, the per-step arm state (pose,
//! Jacobian, mass matrix; the Cartesian inertia on demand) read from MuJoCo without
//! allocation, and the [`Plant`] that reads states and writes torques and hand forces.

mod arm;
pub mod panda;
mod plant;
mod pose;
mod side;
mod state;

pub use arm::{ArmHandles, MissingArmPart, ARM_DOF};
pub use plant::{Plant, RobotError};
pub use pose::{quat_wxyz, Pose};
pub use side::{Side, UnknownSide};
pub use state::{
    damped_inverse, spd_solve, ArmState, Matrix6x7, Matrix7, Matrix7x6, StateReader, TaskInertia,
    Vector7, LAMBDA_DAMPING,
};
