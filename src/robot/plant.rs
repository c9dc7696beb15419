//! [`Plant`]: one simulated scene with its arms, as a controller sees it: each control cycle
//! is [`Plant::sense`] (`mj_step1`, then the arm states, so that J, M and qfrc_bias describe
//! the current state) and [`Plant::actuate`] (the joint torques and the hands' wrenches, then
//! `mj_step2`). What computes the torques in between lives on a higher floor
//! (`execution::Cycle`). All buffers are allocated once.

use nalgebra::Vector3;

use super::arm::{ArmHandles, MissingArmPart, ARM_DOF};
use super::side::Side;
use super::state::{ArmState, StateReader, Vector7};
use crate::io::profile::{self, Phase};
use crate::mujoco::{Data, MjError, Model};

/// Why a [`Plant`] could not be set up on a model.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The model lacks a joint, motor, body or site of an arm (bad input).
    #[error(transparent)]
    MissingArmPart(#[from] MissingArmPart),
    /// MuJoCo failed while making the data or going to the ready keyframe.
    #[error(transparent)]
    Engine(#[from] MjError),
}

/// A scene's MuJoCo data and its arms.
pub struct Plant<'m> {
    /// The simulation state (objects can be moved through it between cycles).
    pub data: Data<'m>,
    reader: StateReader,
    states: Vec<ArmState>,
    /// External force (N) and torque (Nm) to apply at each end-effector (e.g. a hand).
    ee_wrenches: Vec<(Vector3<f64>, Vector3<f64>)>,
}

impl<'m> Plant<'m> {
    /// Resolves the given arms in `model` and starts from keyframe `ready` if the model has
    /// one.
    pub fn new(model: &'m Model, sides: &[Side]) -> Result<Self, RobotError> {
        let arms: Vec<ArmHandles> = sides
            .iter()
            .map(|&s| ArmHandles::resolve(model, s))
            .collect::<Result<_, _>>()?;
        let n = arms.len();
        let mut data = Data::new(model)?;
        if let Ok(key) = model.key("ready") {
            data.reset_to_key(key)?;
        }
        let mut plant = Plant {
            data,
            reader: StateReader::new(arms, model),
            states: vec![ArmState::default(); n],
            ee_wrenches: vec![(Vector3::zeros(), Vector3::zeros()); n],
        };
        plant.refresh()?;
        Ok(plant)
    }

    /// Recomputes kinematics and re-reads the arm states without stepping.
    pub fn refresh(&mut self) -> Result<(), MjError> {
        self.data.forward()?;
        self.reader.read(&self.data, &mut self.states)
    }

    /// The arms' handles, in session order.
    pub fn arms(&self) -> &[ArmHandles] {
        self.reader.arms()
    }

    /// The arm states of the last [`Plant::sense`] (or `refresh`).
    pub fn states(&self) -> &[ArmState] {
        &self.states
    }

    /// Sets the external force on arm `i`'s end-effector for the following steps, N.
    pub fn set_ee_force(&mut self, i: usize, force: Vector3<f64>) {
        self.ee_wrenches[i] = (force, Vector3::zeros());
    }

    /// Sets the external force (N) and torque (Nm) on arm `i`'s end-effector.
    pub fn set_ee_wrench(&mut self, i: usize, force: Vector3<f64>, torque: Vector3<f64>) {
        self.ee_wrenches[i] = (force, torque);
    }

    /// The summed contact force on arm `i`'s end-effector body, world frame, N.
    pub fn ee_contact_force(&self, i: usize) -> Vector3<f64> {
        let data = &self.data;
        let model = data.model();
        let ee_body = model.site_body(self.reader.arms()[i].ee);
        let mut total = Vector3::zeros();
        for (k, c) in data.contacts().iter().enumerate() {
            let (g1, g2) = c.geoms();
            let (b1, b2) = (model.geom_body(g1), model.geom_body(g2));
            if b1 != ee_body && b2 != ee_body {
                continue;
            }
            let f = data.contact_force(k).unwrap_or_default();
            let frame = nalgebra::Matrix3::from_row_slice(&c.frame());
            // The contact frame's rows are its axes in the world; the force acts on geom2
            // along +normal, hence on geom1 along −normal.
            let world = frame.transpose() * Vector3::new(f[0], f[1], f[2]);
            total += if b1 == ee_body { -world } else { world };
        }
        total
    }

    /// First half of a control cycle: `mj_step1` (positions, velocities, J, M and bias for
    /// the current state), then every arm's state.
    pub fn sense(&mut self) -> Result<(), MjError> {
        {
            let _physics = profile::span(Phase::Physics);
            self.data.step1()?;
        }
        self.reader.read(&self.data, &mut self.states)
    }

    /// Second half: the joint torques of every arm (in session order, Nm) and the hands'
    /// wrenches into MuJoCo, then `mj_step2`.
    pub fn actuate<'a>(
        &mut self,
        torques: impl IntoIterator<Item = &'a Vector7>,
    ) -> Result<(), MjError> {
        self.apply_ee_forces();
        for (arm, t) in self.reader.arms().iter().zip(torques) {
            let tau: [f64; ARM_DOF] = (*t).into();
            arm.write_torque(&mut self.data, &tau);
        }
        let _physics = profile::span(Phase::Physics);
        self.data.step2()
    }

    /// Writes the end-effector forces into xfrc_applied of each end-effector's body, as a force
    /// at the centre of mass plus the torque that moves it to the TCP.
    fn apply_ee_forces(&mut self) {
        let model = self.data.model();
        for (i, arm) in self.reader.arms().iter().enumerate() {
            let body = model.site_body(arm.ee);
            let (f, tau) = self.ee_wrenches[i];
            let com = Vector3::from(self.data.body_com(body));
            let lever = self.states[i].pos - com;
            let torque = lever.cross(&f) + tau;
            let x = self.data.xfrc_applied_mut();
            let b = 6 * body.index();
            x[b..b + 3].copy_from_slice(f.as_slice());
            x[b + 3..b + 6].copy_from_slice(torque.as_slice());
        }
    }
}
