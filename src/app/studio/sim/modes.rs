//! The studio's modes: switching them (with the commands of teaching, teleoperation and
//! hold), and an execution from the approach to its start through the policies' run to its
//! end, where a drag during the run becomes the new demonstration (Algorithm 1b); starting
//! and stopping a recording.

use nalgebra::{UnitQuaternion, Vector3};

use super::recorder::{Execution, Recorder};
use super::{Mode, Sim, TAUGHT_MIN_TRAVEL_M};
use crate::control::{ArmCommand, CouplingCommand};
use crate::execution::{tick, ArmPolicy};
use crate::policy::Recording;
use crate::robot::Side;

impl Sim<'_> {
    /// Switches mode. Entering Execute builds each demonstrated arm's policy and starts the
    /// approach to its start pose; with no demonstration it stays in the current mode.
    pub fn set_mode(&mut self, mode: Mode) {
        if mode == Mode::Execute {
            self.start_execution();
            return;
        }
        if self.mode == Mode::Execute && self.execution.is_some() {
            self.finish_execution("stopped");
        }
        self.mode = mode;
        for i in 0..self.arms.len() {
            let s = &self.cycle.states()[i];
            self.arms[i].attractor = (s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        self.apply_mode_commands();
    }

    pub(super) fn hold_command(
        &self,
        i: usize,
        pos: Vector3<f64>,
        rot: UnitQuaternion<f64>,
    ) -> ArmCommand {
        self.params.hold_command(self.cycle.q(i), pos, rot)
    }

    /// The commands of the teaching, teleoperation and hold modes.
    pub(super) fn apply_mode_commands(&mut self) {
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let command = match self.mode {
                Mode::Teach => ArmCommand::teaching(&s),
                Mode::Teleop | Mode::Hold => {
                    let (p, r) = self.arms[i].attractor;
                    self.hold_command(i, p, r)
                }
                Mode::Execute => continue,
            };
            *self.cycle.command_mut(i) = command;
            let w = self.arms[i].gripper_m;
            self.set_gripper(i, w);
        }
    }

    fn start_execution(&mut self) {
        let mut any = false;
        for i in 0..self.arms.len() {
            let arm = &mut self.arms[i];
            arm.policy = None;
            if let Some(d) = arm.demo.clone() {
                match ArmPolicy::new(d, arm.base, self.params.ggp) {
                    Ok(p) => {
                        arm.policy = Some(p);
                        any = true;
                    }
                    Err(e) => {
                        let text =
                            format!("the {} demonstration cannot make a policy: {e}", arm.side);
                        self.say(text);
                    }
                }
            }
        }
        if !any {
            self.say(
                "nothing to execute: record a demonstration (R in teach mode), or drop a \
                 .csv/.npz demonstration on the window"
                    .to_owned(),
            );
            return;
        }
        let now = self.time();
        self.execution = Some(Execution {
            started_s: None,
            approach_since_s: now,
            dragged: vec![false; self.arms.len()],
            recorder: Recorder::new(&Side::BOTH, now, self.params.rate_hz),
        });
        self.mode = Mode::Execute;
        // Arms without a policy hold where they are; the others approach their starts.
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let (p, r) = self.arms[i]
                .policy
                .as_ref()
                .map_or((s.pos, s.rot), ArmPolicy::start_pose_world);
            self.arms[i].attractor = (s.pos, s.rot);
            *self.cycle.command_mut(i) = self.hold_command(i, p, r);
        }
        self.cycle.set_coupling(None);
        self.say("execute: approaching the demonstrations' start poses".to_owned());
    }

    /// Ends an execution: if an arm was dragged while the policies ran, the recording of the
    /// run becomes the demonstration of every executing arm (Algorithm 1b); then hold.
    fn finish_execution(&mut self, why: &str) {
        let Some(ex) = self.execution.take() else {
            return;
        };
        let ran = ex.started_s.map_or(0.0, |t0| self.time() - t0);
        let corrected: Vec<Side> = (0..self.arms.len())
            .filter(|&i| ex.dragged[i] && self.arms[i].policy.is_some())
            .map(|i| self.arms[i].side)
            .collect();
        let mut text = format!("execution {why} after {ran:.1} s");
        if !corrected.is_empty() && ex.recorder.len() >= 2 {
            let rec = ex.recorder.recording();
            let mut replaced = Vec::new();
            for i in 0..self.arms.len() {
                if self.arms[i].policy.is_some() {
                    if let Some(d) = rec.arm(self.arms[i].side) {
                        self.arms[i].demo = Some(d.clone());
                        replaced.push(self.arms[i].side.name());
                    }
                }
            }
            text.push_str(&format!(
                "; interactive correction of the {} arm: the run's recording ({} samples) is \
                 the new demonstration of {}",
                corrected
                    .iter()
                    .map(|s| s.name())
                    .collect::<Vec<_>>()
                    .join(" and "),
                ex.recorder.len(),
                replaced.join(" and ")
            ));
            self.last_recording = Some(rec);
        }
        self.say(text);
        for arm in &mut self.arms {
            arm.policy = None;
        }
        self.mode = Mode::Hold;
        for i in 0..self.arms.len() {
            let s = &self.cycle.states()[i];
            self.arms[i].attractor = (s.pos, s.rot);
        }
        self.cycle.set_coupling(None);
        self.apply_mode_commands();
    }

    /// Starts or stops recording. A stopped recording is kept for saving and becomes the
    /// demonstration of each arm that moved during it.
    pub fn toggle_recording(&mut self) {
        match self.recorder.take() {
            None => {
                self.recorder = Some(Recorder::new(&Side::BOTH, self.time(), self.params.rate_hz));
                let text = format!("recording at {} Hz", self.params.rate_hz);
                self.say(text);
            }
            Some(rec) => {
                let n = rec.len();
                if n < 2 {
                    self.say(format!("recording stopped: only {n} samples, not kept"));
                    return;
                }
                let travel = rec.travel();
                let recording = rec.recording();
                let mut taught = Vec::new();
                for (i, t) in travel.iter().enumerate() {
                    if *t > TAUGHT_MIN_TRAVEL_M {
                        if let Some(d) = recording.arm(self.arms[i].side) {
                            self.set_demo(i, d.clone());
                            taught.push(self.arms[i].side.name());
                        }
                    }
                }
                let text = format!(
                    "recording stopped ({n} samples, {:.2} s); {}",
                    (n - 1) as f64 / self.params.rate_hz,
                    if taught.is_empty() {
                        "no arm moved more than 1 cm, no demonstration changed".to_owned()
                    } else {
                        format!("it is the demonstration of {}", taught.join(" and "))
                    }
                );
                self.say(text);
                self.last_recording = Some(recording);
            }
        }
    }

    /// The recording to save: the one in progress, or the last one.
    pub fn recording_to_save(&self) -> Option<Recording> {
        match &self.recorder {
            Some(r) if r.len() >= 2 => Some(r.recording()),
            _ => self.last_recording.clone(),
        }
    }

    pub(super) fn execution_tick(&mut self, t: f64) {
        let Some(ex) = self.execution.as_ref() else {
            return;
        };
        if ex.started_s.is_none() {
            let at_start = (0..self.arms.len()).all(|i| {
                let s = &self.cycle.states()[i];
                let c = self.cycle.command(i);
                (s.pos - c.goal_pos).norm() < self.params.approach_tolerance_m
                    && s.twist.norm() < 0.02
            });
            if at_start || t - ex.approach_since_s > self.params.approach_timeout_s {
                for arm in &mut self.arms {
                    if let Some(p) = arm.policy.as_mut() {
                        p.reset();
                    }
                }
                if let Some(ex) = self.execution.as_mut() {
                    ex.started_s = Some(t);
                    ex.recorder = Recorder::new(&Side::BOTH, t, self.params.rate_hz);
                }
                self.say("execute: the policies run (drag an arm to correct it)".to_owned());
            } else {
                return;
            }
        }
        for i in 0..self.arms.len() {
            let s = self.cycle.states()[i].clone();
            let Some(p) = self.arms[i].policy.as_mut() else {
                continue;
            };
            let out = p.update(&s.pos);
            tick::follow(
                &mut self.cycle,
                &self.params,
                i,
                out.goal_world,
                out.goal_rot_world,
                out.beta,
            );
            let width = tick::opening(self.params.grasp_below_m, out.gripper);
            self.set_gripper(i, width);
        }
        let coupling = match (self.coupled, &self.arms[..]) {
            (true, [l, r]) if l.policy.is_some() && r.policy.is_some() => Some(
                CouplingCommand::between(self.cycle.command(0), self.cycle.command(1)),
            ),
            _ => None,
        };
        self.cycle.set_coupling(coupling);
        let done = (0..self.arms.len()).all(|i| self.finished(i));
        if done {
            self.finish_execution("finished");
        }
    }

    /// An arm without a policy is finished; one with a policy at its last node near the end.
    fn finished(&self, i: usize) -> bool {
        match &self.arms[i].policy {
            None => true,
            Some(p) => p.finished(
                &self.cycle.states()[i],
                self.params.finish_tolerance_m,
                self.params.finish_tolerance_rad,
            ),
        }
    }
}
