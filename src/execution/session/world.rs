//! [`World`]: what the experimenter and an input device do to a session's scene between
//! control steps.

use nalgebra::{UnitQuaternion, Vector3};

/// An attractor pose set from outside the session: position (world, m) and orientation.
pub(super) type Attractor = (Vector3<f64>, UnitQuaternion<f64>);

/// What the experimenter does to the scene between control steps (from a session's hook):
/// put the followed object down somewhere; and what an input device commands (a teleoperator's
/// attractors). The teacher's hand acts through [`Teacher`](crate::teacher::Teacher).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct World {
    pub(super) place: Option<(Vector3<f64>, f64)>,
    /// Per arm (at most two): the attractor a teleoperation device sets for the next steps.
    pub(super) attractors: [Option<Attractor>; 2],
    /// The person starts the shared clock's execution again ([`World::restart_execution`]).
    pub(super) restart: bool,
}

impl World {
    /// Puts the followed object at `pos` (world, m), upright, turned by `yaw` rad about z, at
    /// rest, before the next step.
    pub fn place_object(&mut self, pos: Vector3<f64>, yaw: f64) {
        self.place = Some((pos, yaw));
    }

    /// Starts the execution again from its first sample, as a person does who runs the
    /// authors' `execute_dual` once more: with a shared clock ([`Clock::Shared`](crate::execution::Clock::Shared)) its index goes
    /// back to 0; each arm's own GGP re-localises its time belief from where the arm is, so for
    /// the per-arm clock this changes nothing.
    pub fn restart_execution(&mut self) {
        self.restart = true;
    }

    /// Sets arm `arm`'s attractor (world, m, and orientation) for the next steps, as a
    /// teleoperation device does: the arm holds it with the session's nominal stiffness, its
    /// nullspace posture where the arm is (an arm with a policy or in teaching mode ignores it).
    /// Arms beyond the second are ignored.
    pub fn set_attractor(&mut self, arm: usize, pos: Vector3<f64>, rot: UnitQuaternion<f64>) {
        if let Some(a) = self.attractors.get_mut(arm) {
            *a = Some((pos, rot));
        }
    }
}
