//! Problems of a dual-arm task.

use crate::execution::SessionError;
use crate::mujoco::MjError;
use crate::robot::Side;

/// Problems of a dual-arm task.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// MuJoCo failed, or a name is not in the scene.
    #[error(transparent)]
    Engine(#[from] MjError),
    /// A session could not be set up.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A recording lacks an arm the task needs.
    #[error("the recording has no {side} arm")]
    MissingArm {
        /// The arm.
        side: Side,
    },
    /// The demonstration never opened the gripper again after grasping.
    #[error("the {side} demonstration never released the object")]
    NeverReleased {
        /// The arm.
        side: Side,
    },
}

impl crate::experiment::study::StudyProblem for TaskError {
    fn engine(&self) -> Option<&MjError> {
        match self {
            TaskError::Engine(m) => Some(m),
            TaskError::Session(e) => e.engine(),
            TaskError::MissingArm { .. } | TaskError::NeverReleased { .. } => None,
        }
    }
}

impl From<TaskError> for crate::experiment::study::StudyError {
    fn from(e: TaskError) -> Self {
        crate::experiment::study::StudyError::Task(crate::experiment::study::StudyFault::new(e))
    }
}
