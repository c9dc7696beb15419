//! What a policy tick commands, one code for a [`Session`](super::Session), a
//! [`Stepper`](super::Stepper) and the live viewer: an arm following its attractor
//! ([`follow`]), the coupling between two arms' goals (eq. 16–17, [`couple`]), and the
//! grippers' set points ([`Grippers`]: the grasp rule, reached at the gripper's speed).

use nalgebra::{UnitQuaternion, Vector3};

use super::cycle::Cycle;
use super::params::SessionParams;
use crate::control::{ArmCommand, CouplingCommand};
use crate::robot::panda;

/// Commands arm `i` of `cycle` to follow the attractor `goal_pos`, `goal_rot` (world frame)
/// with eq. 15's stiffness factor `beta`: the nominal stiffness of `params`, the nullspace at
/// the arm's posture now.
pub fn follow(
    cycle: &mut Cycle,
    params: &SessionParams,
    i: usize,
    goal_pos: Vector3<f64>,
    goal_rot: UnitQuaternion<f64>,
    beta: f64,
) {
    let s = &cycle.states()[i];
    let hold = params.hold_command(cycle.q(i), s.pos, s.rot);
    *cycle.command_mut(i) = ArmCommand {
        goal_pos,
        goal_rot,
        beta,
        ..hold
    };
}

/// Couples the two arms of `cycle` from their commands' goals (Δx_rel^des, eq. 16–17) when
/// `params` couples them; uncouples them otherwise (and for one arm).
pub fn couple(cycle: &mut Cycle, params: &SessionParams) {
    let coupling = match (params.coupling, cycle.commands()) {
        (Some(_), [left, right]) => Some(CouplingCommand::between(left, right)),
        _ => None,
    };
    cycle.set_coupling(coupling);
}

/// The opening commanded for a policy's (or a recording's) gripper width, m: closed below
/// `grasp_below_m` and fully open above it (the authors' binary interface), or the width
/// itself without a threshold.
pub fn opening(grasp_below_m: Option<f64>, width: f64) -> f64 {
    match grasp_below_m {
        Some(th) if width < th => 0.0,
        Some(_) => panda::GRIPPER_MAX_OPENING,
        None => width,
    }
}

/// The grippers' set points: what each is commanded to open to, and how the set point gets
/// there (at once, or at the gripper's speed).
#[derive(Debug, Clone, PartialEq)]
pub struct Grippers {
    target: Vec<Option<f64>>,
    /// Widths below this close the gripper, the others open it fully (the authors'
    /// interface); None: the width itself.
    grasp_below_m: Option<f64>,
    /// The set point's speed, m/s of opening; None: at once.
    speed_m_per_s: Option<f64>,
}

impl Grippers {
    /// Nothing commanded yet for `arms` arms, with the grasp rule and speed of `params`.
    pub fn new(arms: usize, params: &SessionParams) -> Grippers {
        Grippers {
            target: vec![None; arms],
            grasp_below_m: params.grasp_below_m,
            speed_m_per_s: params.gripper_speed_m_per_s,
        }
    }

    /// The opening commanded for a policy's (or a recording's) width, m ([`opening`]).
    pub fn width(&self, width: f64) -> f64 {
        opening(self.grasp_below_m, width)
    }

    /// Commands arm `i`'s gripper to `width`, m, if it has a gripper (reached over the next
    /// cycles, [`Grippers::ramp`]). With a bounded speed, a new command moves the fingers from
    /// where they are, as the Franka Hand's move and grasp actions do (not from the last set
    /// point, which a grasp leaves inside the object).
    pub fn set(&mut self, cycle: &mut Cycle, i: usize, width: f64) {
        let Some(g) = cycle.arms()[i].gripper else {
            return;
        };
        if self.speed_m_per_s.is_some() && self.target[i] != Some(width) {
            let data = &mut cycle.plant_mut().data;
            let opening = data.actuator_length()[g.index()];
            data.ctrl_mut()[g.index()] = opening.clamp(0.0, panda::GRIPPER_MAX_OPENING);
        }
        self.target[i] = Some(width);
    }

    /// Moves each commanded gripper's set point towards its target by at most the speed over
    /// one control period `dt`, s (or onto it without a speed bound): before every cycle.
    pub fn ramp(&self, cycle: &mut Cycle, dt: f64) {
        for (i, target) in self.target.iter().enumerate() {
            let (Some(g), Some(target)) = (cycle.arms()[i].gripper, *target) else {
                continue;
            };
            let ctrl = &mut cycle.plant_mut().data.ctrl_mut()[g.index()];
            *ctrl = match self.speed_m_per_s {
                Some(v) => {
                    let step = v * dt;
                    *ctrl + (target - *ctrl).clamp(-step, step)
                }
                None => target,
            };
        }
    }
}
