//! Execution, fifth floor: the 1 kHz control [`Cycle`] (the one driver of the simulation),
//! each arm's pose + time-belief policy ([`ArmPolicy`]), Algorithm 1 of the paper as a
//! [`Session`] with the simulated teacher, the typed time series it logs ([`log`]) and the
//! full joint positions a replay needs ([`replay`]), and a person's inputs ([`input`]: rate
//! commands integrated into the attractors by two 6-D mice, or into their hands on the plates).

mod arm;
mod cycle;
pub mod input;
pub mod log;
mod params;
mod policy;
pub mod replay;
pub mod safety;
mod session;

pub use arm::SessionArm;
pub use cycle::Cycle;
pub use log::{LogRow, Phase};
pub use params::{
    Clock, Flow, HandEffort, SessionError, SessionParams, SessionResult, GRASP_BELOW_M,
    GRIPPER_SPEED,
};
pub use policy::{ArmPolicy, PolicyOut};
pub use replay::{QposFrame, RunScene};
pub use safety::SafetyPeaks;
pub use session::{Session, World};
