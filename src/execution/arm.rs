//! [`SessionArm`]: one arm of a session: its base frame, its policy, the teacher's force on it,
//! and what the session records of it (the demonstration-format recording in its base frame,
//! its time beliefs, β and world path at the policy rate).

use nalgebra::{Isometry3, Vector3};

use super::params::HandEffort;
use super::policy::ArmPolicy;
use crate::policy::{ArmDemo, Demonstration};
use crate::robot::{quat_wxyz, ArmState, Side};

/// One arm of a session: its frame, its policy, and what the session records of it.
pub struct SessionArm {
    pub(super) side: Side,
    pub(super) base: Isometry3<f64>,
    pub(super) policy: Option<ArmPolicy>,
    /// The teacher's force on it at the last step, N (for the log).
    pub(super) hand_force: Vector3<f64>,
    /// Whether the teacher's hand held it at the last step.
    pub(super) engaged: bool,
    /// What the hand did on it in this run.
    pub(super) effort: HandEffort,
    pub(super) recorded: ArmDemo,
    pub(super) time_beliefs: Vec<(f64, f64)>,
    pub(super) betas: Vec<(f64, f64)>,
    pub(super) path: Vec<(f64, Vector3<f64>)>,
}

impl SessionArm {
    pub(super) fn new(side: Side, base: Isometry3<f64>, policy: Option<ArmPolicy>) -> SessionArm {
        let mut recorded = Demonstration::new(Vec::new(), Vec::new());
        recorded.orientations = Some(Vec::new());
        recorded.gripper = Some(Vec::new());
        SessionArm {
            side,
            base,
            policy,
            hand_force: Vector3::zeros(),
            engaged: false,
            effort: HandEffort::default(),
            recorded,
            time_beliefs: Vec::new(),
            betas: Vec::new(),
            path: Vec::new(),
        }
    }

    /// Forgets what an earlier run recorded, and rewinds the policy to its start.
    pub(super) fn restart(&mut self) {
        let fresh = SessionArm::new(self.side, self.base, None);
        let policy = self.policy.take();
        *self = SessionArm { policy, ..fresh };
        if let Some(p) = self.policy.as_mut() {
            p.reset();
        }
    }

    /// Appends the arm's pose (base frame) and gripper width, and its world position, at
    /// session time t.
    pub(super) fn record(&mut self, t: f64, s: &ArmState, gripper_width: f64) {
        let local = self.base.inverse() * Isometry3::from_parts(s.pos.into(), s.rot);
        let demo = &mut self.recorded;
        demo.times.push(t);
        demo.positions.push(local.translation.vector.into());
        if let Some(o) = demo.orientations.as_mut() {
            // q and −q are the same rotation; keep the recording continuous (no sign flips
            // between samples), starting from the w ≥ 0 hemisphere.
            let mut q = quat_wxyz(&local.rotation);
            if let Some(prev) = o.last() {
                let dot: f64 = (0..4).map(|k| q[k] * prev[k]).sum();
                if dot < 0.0 {
                    q = q.map(|v| -v);
                }
            }
            o.push(q);
        }
        if let Some(g) = demo.gripper.as_mut() {
            g.push(gripper_width);
        }
        self.path.push((t, s.pos));
    }
}
