//! How a session moves the arms: holding and approaching poses, the policies' ticks at the
//! recording rate (per-arm or shared clock) and the grippers' set points.

use nalgebra::{UnitQuaternion, Vector3};

use super::Session;
use crate::control::{ArmCommand, Mode};
use crate::execution::log::Phase;
use crate::execution::logger::Logger;
use crate::execution::params::Clock;
use crate::execution::{scene_view, tick};
use crate::mujoco::MjError;

impl Session<'_> {
    /// Holding `pos`, `rot` with the session's nominal stiffness, nullspace at the arm's
    /// current posture.
    pub(super) fn hold_command(
        &self,
        i: usize,
        pos: Vector3<f64>,
        rot: UnitQuaternion<f64>,
    ) -> ArmCommand {
        self.params.hold_command(self.cycle.q(i), pos, rot)
    }

    /// Moves the arms to the given world poses (None: hold where it is) with the nominal
    /// stiffness, until every arm is within the approach tolerance and at rest, or at the
    /// approach timeout. Nothing is logged: use it to set a scene up before [`Session::run`].
    pub fn move_to(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        let saved = std::mem::replace(
            &mut self.log,
            Logger::new(self.params.log_rate_hz, self.cycle.dt()),
        );
        let result = self.approach_to(targets);
        self.log = saved;
        result
    }

    /// Moves the arms to `targets` (phase "approach"), uncoupled.
    pub(super) fn approach_to(
        &mut self,
        targets: &[Option<(Vector3<f64>, UnitQuaternion<f64>)>],
    ) -> Result<(), MjError> {
        scene_view::aim(&mut self.cycle, &self.params, targets);
        let dt = self.cycle.dt();
        let steps = (self.params.approach_timeout_s / dt) as usize;
        let settle_steps = (0.2 / dt) as usize;
        let mut settled = 0usize;
        for _ in 0..steps {
            self.cycle.step()?;
            self.log_step(Phase::Approach);
            settled = if self.arms_at_their_goals() {
                settled + 1
            } else {
                0
            };
            if settled > settle_steps {
                break;
            }
        }
        Ok(())
    }

    /// Whether every arm is within the approach tolerance of its goal and at rest.
    pub(super) fn arms_at_their_goals(&self) -> bool {
        scene_view::at_goals(&self.cycle, &self.params)
    }

    /// The longest execution: the demonstrations' duration times `max_duration_factor` plus
    /// `extra_time_s`, or the teacher's script if that is longer.
    pub(super) fn time_limit(&self) -> f64 {
        let demo_duration = self
            .arms
            .iter()
            .filter_map(|a| a.policy.as_ref())
            .map(|p| p.demo().duration())
            .fold(0.0, f64::max);
        (demo_duration * self.params.max_duration_factor + self.params.extra_time_s)
            .max(self.teacher.end())
    }

    /// One policy step of every arm at session time `t`: taught arms go into teaching mode,
    /// arms with a policy follow it (attractor, β, gripper), the others hold; then the
    /// teacher's gripper button, the recording, and the coupling command from the goals.
    pub(super) fn policy_tick(&mut self, t: f64) {
        let shared = self.shared_step(t);
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            if self.teacher.demonstrating(i, t) {
                *self.cycle.command_mut(i) = ArmCommand::teaching(&s);
            } else if let Some(p) = self.arms[i].policy.as_mut() {
                let out = match shared {
                    Some(k) => p.play(k, &s.pos),
                    None => p.update(&s.pos),
                };
                tick::follow(
                    &mut self.cycle,
                    &self.params,
                    i,
                    out.goal_world,
                    out.goal_rot_world,
                    out.beta,
                );
                let arm = &mut self.arms[i];
                arm.time_beliefs.push((t, out.time_belief));
                arm.betas.push((t, out.beta));
                let width = self.grippers.width(out.gripper);
                self.grippers.set(&mut self.cycle, i, width);
            } else if self.cycle.command(i).mode == Mode::Teaching {
                // After a demonstration the arm stiffens where it was left.
                *self.cycle.command_mut(i) = self.hold_command(i, s.pos, s.rot);
            }
            // The teacher's button overrides the policy's gripper.
            if let Some(w) = self.teacher.gripper(i, t) {
                self.grippers.set(&mut self.cycle, i, w);
            }
            self.record(i, t);
        }
        tick::couple(&mut self.cycle, &self.params);
    }

    /// The shared clock's index for this policy step, advanced first if every arm is within
    /// the clock's distance of its recorded pose at the current index (the authors'
    /// `continue_dual_traj`); None when the arms keep their own time (the per-arm clock, or
    /// an arm that is not run by a policy now).
    pub(super) fn shared_step(&mut self, t: f64) -> Option<usize> {
        let Clock::Shared { within_m } = self.params.clock else {
            return None;
        };
        let run = (0..self.arms.len())
            .all(|i| self.arms[i].policy.is_some() && !self.teacher.demonstrating(i, t));
        if !run {
            return None;
        }
        let k = self.shared_index;
        let near = self.arms.iter().enumerate().all(|(i, a)| {
            let p = a.policy.as_ref().expect("checked above");
            (self.cycle.states()[i].pos - p.pose_at(k).0).norm() <= within_m
        });
        // The index names the pose the attractor is set to now; it moves on after it is sent
        // (the authors set the attractor, then `index += 1`).
        if near {
            self.shared_index = k + 1;
        }
        Some(if near { k } else { k.saturating_sub(1) })
    }
}
