//! Advancing the studio's simulation by one control period: the teleoperated attractor, the
//! recording-rate tick (commands, policies, recordings), the mouse's springs on the hands
//! (one, or both together), the grippers; and what the overlay shows of each arm.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::{ArmView, Mode, Sim, Teleop, TELEOP_SPEED_M_S, TELEOP_SPEED_RAD_S};
use crate::control::Mode as LawMode;
use crate::execution::ArmPolicy;
use crate::mujoco::render::Perturbation;
use crate::mujoco::MjError;
use crate::robot::panda;

impl Sim<'_> {
    /// Opens or closes the selected arm's gripper (teaching, teleoperation, hold).
    pub fn toggle_gripper(&mut self, i: usize) {
        let arm = &mut self.arms[i];
        arm.gripper_m = if arm.gripper_m > 0.5 * panda::GRIPPER_MAX_OPENING {
            0.0
        } else {
            panda::GRIPPER_MAX_OPENING
        };
        let w = arm.gripper_m;
        self.set_gripper(i, w);
    }

    pub(super) fn set_gripper(&mut self, i: usize, width: f64) {
        if let Some(g) = self.cycle.arms()[i].gripper {
            self.cycle.plant_mut().data.ctrl_mut()[g.index()] = width;
        }
    }

    /// Starts pulling both hands: the selected one with `perturbation`, the other arm's hand
    /// following it at its current offset (the "both hands" mode).
    pub fn follow_with_other_hand(&mut self) -> Result<(), MjError> {
        self.follower = None;
        let Some(i) = self.selected_arm() else {
            return Ok(());
        };
        if !self.perturbation.is_active() {
            return Ok(());
        }
        let other = 1 - i;
        let mut p = Perturbation::new();
        p.grab(self.data(), self.arms[other].hand)?;
        let offset = Vector3::from(p.reference()) - Vector3::from(self.perturbation.reference());
        self.follower = Some((p, offset));
        Ok(())
    }

    /// Stops pulling (the selection stays).
    pub fn release(&mut self) {
        self.perturbation.stop();
        self.follower = None;
    }

    /// Advances the simulation by one control period with the teleoperation keys `teleop`
    /// (applied to the selected arm in teleoperation mode).
    pub fn step(&mut self, teleop: &Teleop) -> Result<(), MjError> {
        let dt = self.dt();
        if self.mode == Mode::Teleop {
            if let Some(i) = self.selected_arm() {
                let (p, r) = &mut self.arms[i].attractor;
                *p += Vector3::from(teleop.translate) * (TELEOP_SPEED_M_S * dt);
                let w = Vector3::from(teleop.rotate) * (TELEOP_SPEED_RAD_S * dt);
                if w.norm() > 0.0 {
                    *r = UnitQuaternion::from_scaled_axis(w) * *r;
                }
                let (p, r) = self.arms[i].attractor;
                let command = self.hold_command(i, p, r);
                *self.cycle.command_mut(i) = command;
            }
        }
        let t = self.time();
        if t + 0.5 * dt >= self.next_tick_s {
            self.tick(t)?;
            self.next_tick_s = t + 1.0 / self.params.rate_hz;
        }
        self.apply_pull()?;
        self.cycle.step()
    }

    /// The mouse's springs: MuJoCo computes them into `xfrc_applied`; the hands' entries are
    /// handed to the plant as end-effector wrenches (it writes those bodies' entries itself),
    /// with the torque that keeps the force acting at the centre of mass.
    fn apply_pull(&mut self) -> Result<(), MjError> {
        if let Some((f, offset)) = self.follower.as_mut() {
            let r = Vector3::from(self.perturbation.reference()) + *offset;
            f.set_reference(r.into());
        }
        let data = &mut self.cycle.plant_mut().data;
        data.xfrc_applied_mut().fill(0.0);
        self.perturbation.apply(data)?;
        if let Some((f, _)) = &self.follower {
            f.apply(data)?;
        }
        for i in 0..self.arms.len() {
            let hand = self.arms[i].hand;
            let data = &mut self.cycle.plant_mut().data;
            let b = 6 * hand.index();
            let x = data.xfrc_applied_mut();
            let f = Vector3::new(x[b], x[b + 1], x[b + 2]);
            let tau = Vector3::new(x[b + 3], x[b + 4], x[b + 5]);
            x[b..b + 6].fill(0.0);
            let com = Vector3::from(data.body_com(hand));
            let lever = self.cycle.states()[i].pos - com;
            self.cycle.set_ee_wrench(i, f, tau - lever.cross(&f));
            self.arms[i].pull_n = f;
            if f.norm() > 0.0 {
                if let Some(ex) = self.execution.as_mut() {
                    if ex.started_s.is_some() {
                        ex.dragged[i] = true;
                    }
                }
            }
        }
        Ok(())
    }

    /// One step at the recording rate: the modes' commands, the policies, the recordings.
    fn tick(&mut self, t: f64) -> Result<(), MjError> {
        match self.mode {
            Mode::Teach => self.apply_mode_commands(),
            Mode::Execute => self.execution_tick(t),
            Mode::Teleop | Mode::Hold => {}
        }
        let poses: Vec<(Isometry3<f64>, f64)> = (0..self.arms.len())
            .map(|i| {
                let s = &self.cycle.states()[i];
                let local =
                    self.arms[i].base.inverse() * Isometry3::from_parts(s.pos.into(), s.rot);
                let width = self.cycle.arms()[i].gripper.map_or(0.0, |g| {
                    self.cycle.plant().data.actuator_length()[g.index()]
                });
                (local, width)
            })
            .collect();
        for rec in [
            self.recorder.as_mut(),
            self.execution
                .as_mut()
                .filter(|e| e.started_s.is_some())
                .map(|e| &mut e.recorder),
        ]
        .into_iter()
        .flatten()
        {
            if t + 1e-9 >= rec.next_s {
                for (i, (local, width)) in poses.iter().enumerate() {
                    rec.push(i, t, local, *width);
                }
                rec.next_s += rec.period_s;
            }
        }
        Ok(())
    }
    /// What the overlay shows of each arm.
    pub fn arm_views(&self) -> Vec<ArmView> {
        let plant = self.cycle.plant();
        (0..self.arms.len())
            .map(|i| {
                let arm = &self.arms[i];
                let command = self.cycle.command(i);
                let policy = arm
                    .policy
                    .as_ref()
                    .filter(|_| {
                        command.mode != LawMode::Teaching
                            && self
                                .execution
                                .as_ref()
                                .is_some_and(|e| e.started_s.is_some())
                    })
                    .map(ArmPolicy::last);
                ArmView {
                    side: arm.side,
                    k_lin_n_per_m: self.cycle.torques()[i].law.stiffness_linear.trace() / 3.0,
                    sigma: policy.map(|p| p.sigma),
                    time_belief_s: policy.map(|p| p.time_belief),
                    gripper_m: plant.arms()[i]
                        .gripper
                        .map(|g| plant.data.actuator_length()[g.index()]),
                    f_ext_n: (plant.ee_contact_force(i) + arm.pull_n).norm(),
                    has_demo: arm.demo.is_some(),
                }
            })
            .collect()
    }
}
