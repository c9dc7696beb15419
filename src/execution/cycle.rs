//! [`Cycle`]: the 1 kHz control cycle of the paper's impedance controller, the one driver of
//! the simulation (sessions, controller checks and benchmarks all step through it):
//! `mj_step1` and the arm states ([`Plant::sense`]), the law for every arm with the optional
//! coupling ([`Controller::compute`]), then the torques and `mj_step2` ([`Plant::actuate`]).
//! Nothing is allocated per step.

use nalgebra::Vector3;

use super::safety::{CycleBounds, CycleSample, SafetyPeaks};
use crate::control::{ArmCommand, ArmTorque, Controller, CouplingCommand};
use crate::io::profile::{self, Phase};
use crate::mujoco::{MjError, Model};
use crate::robot::{ArmHandles, ArmState, Plant, RobotError, Side, Vector7};

/// A plant, its controller, and the commands the controller reads each cycle.
pub struct Cycle<'m> {
    plant: Plant<'m>,
    controller: Controller,
    commands: Vec<ArmCommand>,
    coupling: Option<CouplingCommand>,
    torques: Vec<ArmTorque>,
    /// Per arm: the safety peaks since the last [`Cycle::take_safety`], the torque sent the
    /// cycle before, and whether the hand pushes now.
    safety: Vec<SafetyPeaks>,
    previous_tau: Vec<Option<Vector7>>,
    pushed: Vec<bool>,
}

impl<'m> Cycle<'m> {
    /// The arms `sides` of `model` (from keyframe "ready" if it has one) under `controller`
    /// (built with one rate limiter per arm), each commanded to hold where it starts with the
    /// paper's stiffness.
    pub fn new(
        model: &'m Model,
        sides: &[Side],
        controller: Controller,
    ) -> Result<Self, RobotError> {
        let plant = Plant::new(model, sides)?;
        let commands = plant
            .states()
            .iter()
            .map(|s| ArmCommand::hold(s.pos, s.rot, s.q))
            .collect();
        Ok(Cycle {
            torques: vec![ArmTorque::default(); sides.len()],
            safety: vec![SafetyPeaks::default(); sides.len()],
            previous_tau: vec![None; sides.len()],
            pushed: vec![false; sides.len()],
            plant,
            controller,
            commands,
            coupling: None,
        })
    }

    /// One control cycle with the current commands and coupling.
    pub fn step(&mut self) -> Result<(), MjError> {
        let _cycle = profile::span(Phase::Cycle);
        self.plant.sense()?;
        self.controller.compute(
            self.plant.states(),
            &self.commands,
            self.coupling.as_ref(),
            &mut self.torques,
        );
        let (t_s, dt_s) = (self.time(), self.dt());
        let params = &self.controller.params;
        let coupled = self.coupling.is_some() && self.controller.coupling.stiffness > 0.0;
        let bounds = CycleBounds {
            v_max_m_per_s: params.limits.linear.v_max,
            f_max_n: params.limits.linear.f_max,
            tau_max_nm: params.limits.angular.f_max,
            coupling_f_max_n: if coupled {
                self.controller.coupling.limits.f_max
            } else {
                0.0
            },
            saturation: params.saturation,
        };
        // The Panda's own limits (Franka's datasheet), whatever the controller is set to clamp.
        let torque_max = &crate::robot::panda::TORQUE_MAX;
        for (i, t) in self.torques.iter().enumerate() {
            self.safety[i].observe(&CycleSample {
                t_s,
                dt_s,
                tau: &t.tau,
                demand: &t.demand,
                torque_clamped: t.torque_clamped,
                rate_clamped: t.rate_clamped,
                previous_tau: self.previous_tau[i].as_ref(),
                torque_max,
                spring: &t.law.spring,
                damping: &t.law.damping,
                coupling_spring: &t.coupling_spring,
                twist: &self.plant.states()[i].twist,
                pushed: self.pushed[i],
                bounds,
            });
            self.previous_tau[i] = Some(t.tau);
        }
        self.plant.actuate(self.torques.iter().map(|t| &t.tau))
    }

    /// Every arm's safety peaks since the last call (or the start), with its side, in session
    /// order; starts afresh.
    pub fn take_safety(&mut self) -> Vec<(Side, SafetyPeaks)> {
        let sides = self.plant.arms().iter().map(|a| a.side);
        sides
            .zip(self.safety.iter_mut().map(std::mem::take))
            .collect()
    }

    /// Runs `duration` seconds of cycles (rounded to whole steps).
    pub fn run_for(&mut self, duration: f64) -> Result<(), MjError> {
        let n = (duration / self.dt()).round() as usize;
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The control period (the model's time step), s.
    pub fn dt(&self) -> f64 {
        self.plant.data.model().timestep()
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.plant.data.time()
    }

    /// The plant (its data, states and arms).
    pub fn plant(&self) -> &Plant<'m> {
        &self.plant
    }

    /// The plant, to move objects or recompute kinematics between cycles.
    pub fn plant_mut(&mut self) -> &mut Plant<'m> {
        &mut self.plant
    }

    /// The arms' handles, in session order.
    pub fn arms(&self) -> &[ArmHandles] {
        self.plant.arms()
    }

    /// The arm states of the last cycle.
    pub fn states(&self) -> &[ArmState] {
        self.plant.states()
    }

    /// What arm `i` is commanded.
    pub fn command(&self, i: usize) -> &ArmCommand {
        &self.commands[i]
    }

    /// Every arm's command.
    pub fn commands(&self) -> &[ArmCommand] {
        &self.commands
    }

    /// Arm `i`'s command, to change for the next cycles.
    pub fn command_mut(&mut self, i: usize) -> &mut ArmCommand {
        &mut self.commands[i]
    }

    /// The dual-arm coupling command (eq. 16–17), or None for uncoupled arms.
    pub fn set_coupling(&mut self, coupling: Option<CouplingCommand>) {
        self.coupling = coupling;
    }

    /// The torques sent at the last cycle.
    pub fn torques(&self) -> &[ArmTorque] {
        &self.torques
    }

    /// The controller's gains, limits and rate limiters' memory.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The controller, e.g. to restore its rate limiters after rewinding the simulation.
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// Sets the hand's force (N) and torque (Nm) on arm `i`'s end-effector for the next
    /// cycles, world frame.
    pub fn set_ee_wrench(&mut self, i: usize, force: Vector3<f64>, torque: Vector3<f64>) {
        self.pushed[i] = force != Vector3::zeros() || torque != Vector3::zeros();
        self.plant.set_ee_wrench(i, force, torque);
    }

    /// The posture of arm `i` now, rad.
    pub fn q(&self, i: usize) -> Vector7 {
        self.plant.states()[i].q
    }
}
