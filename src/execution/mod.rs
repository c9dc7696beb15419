//! Execution, fifth floor: the 1 kHz control [`Cycle`] (the one driver of the simulation),
//! each arm's pose + time-belief policy ([`ArmPolicy`]), Algorithm 1 of the paper as a
//! [`Session`] with the simulated teacher, the typed time series it logs ([`log`]) and the
//! full joint positions a replay needs ([`replay`]), a person's inputs ([`input`]: rate
//! commands integrated into the attractors by two 6-D mice, or into their hands on the plates),
//! and the simulation driven one policy step at a time from outside ([`Stepper`]: a Gymnasium
//! environment's step, with SIMPLe's policies as one actor among others, [`PolicyDriver`]).

mod arm;
mod cycle;
mod driver;
pub mod input;
pub mod log;
mod logger;
mod params;
mod policy;
pub mod replay;
pub mod safety;
mod scene_view;
mod session;
mod stepper;
pub mod tick;

pub use arm::SessionArm;
pub use cycle::Cycle;
pub use driver::{PolicyDriver, Pose};
pub use log::{LogRow, Phase};
pub use params::{
    Clock, Flow, HandEffort, SessionError, SessionParams, SessionResult, GRASP_BELOW_M,
    GRIPPER_SPEED,
};
pub use policy::{ArmPolicy, PolicyOut};
pub use replay::{QposFrame, RunScene};
pub use safety::SafetyPeaks;
pub use session::{Session, World};
pub use stepper::{ActionError, ArmAction, StepError, Stepper};
