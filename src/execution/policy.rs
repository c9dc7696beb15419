//! [`ArmPolicy`]: one arm's pose + time-belief GGP over its demonstration, in the arm's base
//! frame, with the orientation and gripper labels, updated at the policy rate.

use nalgebra::{Isometry3, Point3, Quaternion, UnitQuaternion, Vector3};

use crate::control::regulation_factor;
use crate::io::profile::{self, Phase};
use crate::policy::{ArmDemo, Ggp, GgpError, GgpParams};
use crate::robot::ArmState;

/// What the policy commands after an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyOut {
    /// The attractor, world frame, m.
    pub goal_world: Vector3<f64>,
    /// The attractor's orientation (w, x, y, z), world frame: the label's recorded one.
    pub goal_rot_world: UnitQuaternion<f64>,
    /// Gripper width, m: the label's recorded width, 0 if the demonstration has none.
    pub gripper: f64,
    /// The GGP's uncertainty σ ∈ [0, 1] at the end-effector.
    pub sigma: f64,
    /// Eq. 15's stiffness factor.
    pub beta: f64,
    /// The time belief after this update, s.
    pub time_belief: f64,
    /// The selected (most correlated) node.
    pub node: usize,
    /// Its label, the goal's node.
    pub label: usize,
}

/// One arm's policy and its time belief, which persists between updates.
#[derive(Debug, Clone)]
pub struct ArmPolicy {
    demo: ArmDemo,
    ggp: Ggp<3>,
    base: Isometry3<f64>,
    t_b: f64,
    last: PolicyOut,
}

fn unit(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

impl ArmPolicy {
    /// `demo` is in the arm's base frame; `base` maps that frame to the world.
    pub fn new(
        demo: ArmDemo,
        base: Isometry3<f64>,
        params: GgpParams,
    ) -> Result<ArmPolicy, GgpError> {
        let ggp = Ggp::new(demo.positions.clone(), demo.times.clone(), params)?;
        let mut p = ArmPolicy {
            t_b: demo.times[0],
            last: PolicyOut {
                goal_world: Vector3::zeros(),
                goal_rot_world: UnitQuaternion::identity(),
                gripper: 0.0,
                sigma: 0.0,
                beta: 1.0,
                time_belief: demo.times[0],
                node: 0,
                label: 0,
            },
            demo,
            ggp,
            base,
        };
        let (pos, rot) = p.start_pose_world();
        p.last.goal_world = pos;
        p.last.goal_rot_world = rot;
        Ok(p)
    }

    /// The demonstration, in the arm's base frame.
    pub fn demo(&self) -> &ArmDemo {
        &self.demo
    }

    fn pose_world(&self, i: usize) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let p = self.base * Point3::from(Vector3::from(self.demo.positions[i]));
        let q = self
            .demo
            .orientations
            .as_ref()
            .map_or(UnitQuaternion::identity(), |o| unit(o[i]));
        (p.coords, self.base.rotation * q)
    }

    /// The demonstration's first pose, world frame: where execution starts.
    pub fn start_pose_world(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        self.pose_world(0)
    }

    /// The demonstration's last pose, world frame: the goal.
    pub fn end_pose_world(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        self.pose_world(self.demo.len() - 1)
    }

    /// Back to the start of the demonstration (time belief at its first sample).
    pub fn reset(&mut self) {
        self.t_b = self.demo.times[0];
        self.last.time_belief = self.t_b;
        self.last.node = 0;
        self.last.label = 0;
    }

    /// One policy step at the end-effector position `ee_world`: select the node, take its
    /// label as the goal and the goal's time as the new time belief, and regulate β by σ.
    pub fn update(&mut self, ee_world: &Vector3<f64>) -> PolicyOut {
        let _policy = profile::span(Phase::Policy);
        let x = self.base.inverse() * Point3::from(*ee_world);
        let sel = self.ggp.step(&[x.x, x.y, x.z], &mut self.t_b);
        let (goal, rot) = self.pose_world(sel.label);
        self.last = PolicyOut {
            goal_world: goal,
            goal_rot_world: rot,
            gripper: self.demo.gripper.as_ref().map_or(0.0, |g| g[sel.label]),
            sigma: sel.sigma,
            beta: regulation_factor(sel.sigma, self.ggp.sigma_threshold()),
            time_belief: self.t_b,
            node: sel.node,
            label: sel.label,
        };
        self.last
    }

    /// The recorded pose of node `k` (at most the last), world frame.
    pub fn pose_at(&self, k: usize) -> (Vector3<f64>, UnitQuaternion<f64>) {
        self.pose_world(k.min(self.demo.len() - 1))
    }

    /// One step of index playback (the authors' `execute_dual`, a clock shared by two arms):
    /// the attractor is node `k` (at most the last), with its orientation and gripper width,
    /// the stiffness not regulated (β = 1); σ at `ee_world` is reported for the log only, and
    /// the time belief is node `k`'s time.
    pub fn play(&mut self, k: usize, ee_world: &Vector3<f64>) -> PolicyOut {
        let k = k.min(self.demo.len() - 1);
        let x = self.base.inverse() * Point3::from(*ee_world);
        let sel = self.ggp.query(&[x.x, x.y, x.z], self.demo.times[k]);
        let (goal, rot) = self.pose_world(k);
        self.t_b = self.demo.times[k];
        self.last = PolicyOut {
            goal_world: goal,
            goal_rot_world: rot,
            gripper: self.demo.gripper.as_ref().map_or(0.0, |g| g[k]),
            sigma: sel.sigma,
            beta: 1.0,
            time_belief: self.t_b,
            node: k,
            label: k,
        };
        self.last
    }

    /// The output of the last update (before any, the start pose with β = 1).
    pub fn last(&self) -> &PolicyOut {
        &self.last
    }

    /// Whether the last update's goal is the demonstration's final node.
    pub fn at_end(&self) -> bool {
        self.last.label + 1 >= self.demo.len()
    }

    /// Whether the arm in `state` has finished this policy: at its last node and within
    /// `tolerance_m` and `tolerance_rad` of the demonstration's end pose.
    pub fn finished(&self, state: &ArmState, tolerance_m: f64, tolerance_rad: f64) -> bool {
        let (end, end_rot) = self.end_pose_world();
        self.at_end()
            && (state.pos - end).norm() < tolerance_m
            && state.rot.angle_to(&end_rot) < tolerance_rad
    }
}
