//! Safe Cartesian impedance control (paper §IV-C to §IV-E): the per-arm law, safety
//! saturation, stiffness regulation by uncertainty, dual-arm coupling, nullspace and joint
//! limits. Pure functions of the arm state, the command and the parameters.

pub mod controller;
pub mod coupling;
pub mod impedance;
pub mod limits;
pub mod pose_error;
pub mod stiffness;

pub use controller::{ArmTorque, Controller, CouplingCommand};
pub use coupling::{coupling_forces, CouplingParams};
pub use impedance::{
    arm_torque, ArmCommand, ArmOutput, DampingDesign, ImpedanceParams, Mode, NullspaceParams,
};
pub use limits::{JointLimits, TorqueRateLimiter};
pub use pose_error::orientation_error;
pub use stiffness::{regulation_factor, BlockLimits, Principal, SafetyLimits, PAPER_STIFFNESS};
