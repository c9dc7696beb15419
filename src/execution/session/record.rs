//! What a session keeps: the recording at the recording rate, the log at the log rate, and its
//! result when the run ends (every arm finished, the hook stopped it, or the time limit).

use super::Session;
use crate::control::Mode;
use crate::execution::log::{same_hemisphere, LogRow, Phase};
use crate::execution::params::SessionResult;
use crate::execution::policy::ArmPolicy;
use crate::execution::replay::QposFrame;
use crate::policy::{Demonstration, Recording};
use crate::robot::quat_wxyz;

impl Session<'_> {
    /// Whether every arm has finished.
    pub(super) fn all_finished(&self) -> bool {
        (0..self.arms.len()).all(|i| self.finished(i))
    }

    /// Gathers what the run recorded.
    pub(super) fn result(&mut self, duration: f64, start_time: f64) -> SessionResult {
        let finished = (0..self.arms.len()).map(|i| self.finished(i)).collect();
        let mut recording = Recording { arms: Vec::new() };
        let (mut time_beliefs, mut betas, mut paths) = (Vec::new(), Vec::new(), Vec::new());
        let mut effort = Vec::new();
        for arm in &mut self.arms {
            effort.push(std::mem::take(&mut arm.effort));
            let recorded = std::mem::replace(&mut arm.recorded, Demonstration::new(vec![], vec![]));
            recording.arms.push((arm.side, recorded));
            time_beliefs.push(std::mem::take(&mut arm.time_beliefs));
            betas.push(std::mem::take(&mut arm.betas));
            paths.push(std::mem::take(&mut arm.path));
        }
        let safety = self.cycle.take_safety();
        SessionResult {
            recording,
            safety,
            log: std::mem::take(&mut self.log.rows),
            frames: std::mem::take(&mut self.log.frames),
            finished,
            time_beliefs,
            betas,
            duration,
            paths,
            start_time,
            effort,
        }
    }

    /// An arm without a policy is always finished; one with a policy when it has reached its
    /// last node and is close to the end.
    pub fn finished(&self, i: usize) -> bool {
        match &self.arms[i].policy {
            None => true,
            Some(p) => p.finished(
                &self.cycle.states()[i],
                self.params.finish_tolerance_m,
                self.params.finish_tolerance_rad,
            ),
        }
    }

    /// Appends arm i's pose (base frame), gripper width and world path at time t.
    pub(super) fn record(&mut self, i: usize, t: f64) {
        let width = self.cycle.arms()[i].gripper.map_or(0.0, |g| {
            self.cycle.plant().data.actuator_length()[g.index()]
        });
        self.arms[i].record(t, &self.cycle.states()[i], width);
    }

    /// Logs one row per arm every log period.
    pub(super) fn log_step(&mut self, phase: Phase) {
        if !self.log.due() {
            return;
        }
        let t = self.cycle.time();
        let plant = self.cycle.plant();
        let object = self.object.map(|o| plant.data.body_pos(o.body));
        for (i, arm) in self.arms.iter().enumerate() {
            let s = &plant.states()[i];
            let command = self.cycle.command(i);
            let policy = arm
                .policy
                .as_ref()
                .filter(|_| command.mode != Mode::Teaching)
                .map(ArmPolicy::last);
            let gripper = plant.arms()[i]
                .gripper
                .map(|g| plant.data.actuator_length()[g.index()]);
            let quat = self.log.continuous(i, quat_wxyz(&s.rot));
            let row = LogRow {
                t_s: t,
                arm: arm.side,
                pos: s.pos.into(),
                quat,
                goal: command.goal_pos.into(),
                goal_quat: Some(same_hemisphere(quat_wxyz(&command.goal_rot), &quat)),
                goal_gripper_m: plant.arms()[i]
                    .gripper
                    .map(|g| plant.data.ctrl()[g.index()]),
                k_lin_n_per_m: self.cycle.torques()[i].law.stiffness_linear.trace() / 3.0,
                sigma: policy.map(|p| p.sigma),
                beta: policy.map(|p| p.beta),
                time_belief_s: policy.map(|p| p.time_belief),
                f_ext_n: (plant.ee_contact_force(i) + arm.hand_force).norm(),
                gripper_m: gripper,
                phase,
                object,
            };
            self.log.rows.push(row.quantized());
        }
        let frame = QposFrame {
            t_s: t,
            qpos: plant.data.qpos().to_vec(),
        };
        self.log.frames.push(frame.quantized());
    }
}
