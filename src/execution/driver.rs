//! [`PolicyDriver`]: SIMPLe's two arm policies as the actor of a step-at-a-time simulation
//! ([`Stepper`](super::Stepper), a Gymnasium environment): from the arms' poses it gives each
//! arm's action exactly as a [`Session`](super::Session)'s policy tick computes its command
//! (the GGP's goal, its orientation and gripper label, β from σ by eq. 15), so that SIMPLe and
//! a learned policy run through the same step loop.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::params::SessionError;
use super::policy::{ArmPolicy, PolicyOut};
use super::stepper::ArmAction;
use crate::policy::{ArmDemo, GgpParams};
use crate::robot::Side;

/// A pose: position (world, m) and orientation.
pub type Pose = (Vector3<f64>, UnitQuaternion<f64>);

/// Each arm's SIMPLe policy (None: the arm holds where it is).
#[derive(Debug, Clone)]
pub struct PolicyDriver {
    arms: [Option<ArmPolicy>; 2],
}

impl PolicyDriver {
    /// Policies over `demos` (left, right; each in its arm's base frame), with the arms'
    /// base frames `bases` and the GGP's parameters.
    pub fn new(
        demos: [Option<ArmDemo>; 2],
        bases: [Isometry3<f64>; 2],
        ggp: GgpParams,
    ) -> Result<PolicyDriver, SessionError> {
        let [l, r] = demos;
        let make = |d: Option<ArmDemo>, k: usize| {
            d.map(|d| ArmPolicy::new(d, bases[k], ggp))
                .transpose()
                .map_err(|source| SessionError::Policy {
                    side: Side::BOTH[k],
                    source,
                })
        };
        Ok(PolicyDriver {
            arms: [make(l, 0)?, make(r, 1)?],
        })
    }

    /// Where each arm's demonstration starts (None for an arm without one): the approach
    /// target of an execution.
    pub fn start_poses(&self) -> [Option<Pose>; 2] {
        [0, 1].map(|k| self.arms[k].as_ref().map(ArmPolicy::start_pose_world))
    }

    /// Back to the start of the demonstrations.
    pub fn reset(&mut self) {
        for p in self.arms.iter_mut().flatten() {
            p.reset();
        }
    }

    /// One policy step from the arms' poses now: an arm with a policy follows it, one
    /// without holds `poses[k]` with the nominal stiffness.
    pub fn act(&mut self, poses: &[Pose; 2]) -> [ArmAction; 2] {
        [0, 1].map(|k| match self.arms[k].as_mut() {
            Some(p) => {
                let out = p.update(&poses[k].0);
                ArmAction {
                    pos: out.goal_world,
                    rot: out.goal_rot_world,
                    gripper_m: out.gripper,
                    beta: out.beta,
                }
            }
            None => ArmAction {
                pos: poses[k].0,
                rot: poses[k].1,
                gripper_m: crate::robot::panda::GRIPPER_MAX_OPENING,
                beta: 1.0,
            },
        })
    }

    /// Arm `k`'s last policy output (σ, β, time belief, nodes), if it has a policy.
    pub fn last(&self, k: usize) -> Option<&PolicyOut> {
        self.arms.get(k)?.as_ref().map(ArmPolicy::last)
    }

    /// Whether every policy's last goal is its demonstration's final node.
    pub fn at_end(&self) -> bool {
        self.arms.iter().flatten().all(ArmPolicy::at_end)
    }

    /// Arm `k`'s policy, if any.
    pub fn policy(&self, k: usize) -> Option<&ArmPolicy> {
        self.arms.get(k)?.as_ref()
    }
}
