//! What the person sees and does in a session: the observation filled every step, the safety
//! reflex's watch, the hand's forces on the arms and the effort they cost.

use nalgebra::Vector3;

use super::{SafetyWatch, Session};
use crate::execution::scene_view;
use crate::mujoco::{BodyId, MjError};
use crate::robot::panda;
use crate::teacher::{Observation, Reflex};

impl Session<'_> {
    /// Turns on the robot's safety reflex as a person sees it ([`Observation::reflex`]): from
    /// the next run on, the first contact between two bodies of the arms (the two arms, or an
    /// arm with itself, where the scene generates such contacts) or a joint within
    /// `joint_margin_rad` of an end of its range (the Panda's published ranges,
    /// [`panda::JOINT_RANGE`]) is reported, and stays reported until the run ends. It only
    /// reads the simulation: the motion is the same with or without the watch.
    pub fn watch_safety(&mut self, joint_margin_rad: f64) {
        self.watch = Some(SafetyWatch { joint_margin_rad });
    }

    /// The reflex the watch sees now, if any.
    pub(super) fn reflex_now(&self, watch: SafetyWatch) -> Option<Reflex> {
        let plant = self.cycle.plant();
        let model = plant.data.model();
        for c in plant.data.contacts() {
            let (g1, g2) = c.geoms();
            let (b1, b2) = (model.geom_body(g1), model.geom_body(g2));
            let arm = |b: BodyId| self.body_arm.get(b.index()).copied().flatten();
            // Neighbours in the chain touch at their joint (MuJoCo does not filter a link
            // against the base, which is welded to the world): not a collision.
            let adjacent = model.body_parent(b1) == b2 || model.body_parent(b2) == b1;
            if arm(b1).is_some() && arm(b2).is_some() && !adjacent {
                return Some(Reflex::SelfCollision);
            }
        }
        let m = watch.joint_margin_rad;
        let at_limit = plant.states().iter().any(|s| {
            s.q.iter()
                .zip(panda::JOINT_RANGE.iter())
                .any(|(q, [lo, hi])| *q < lo + m || *q > hi - m)
        });
        at_limit.then_some(Reflex::JointLimit)
    }

    /// The teacher's hand on every arm for the next step, from what the person sees.
    pub(super) fn apply_hands(&mut self, t: f64) {
        self.observe(t);
        for i in 0..self.arms.len() {
            let (f, tau) = self.teacher.wrench(i, &self.obs);
            self.cycle.set_ee_wrench(i, f, tau);
            self.arms[i].hand_force = f;
            self.arms[i].engaged = self.teacher.touching(i, t);
        }
    }

    /// Adds the last control step, ending at `t`, to each arm's hand effort: the force applied
    /// over it, and the velocity at its start (the state just sensed, which the force was
    /// computed from).
    pub(super) fn add_effort(&mut self, t: f64, dt: f64) {
        for (arm, hand) in self.arms.iter_mut().zip(&self.obs.hands) {
            let (f, engaged) = (arm.hand_force, arm.engaged);
            arm.effort.add_step(&f, &hand.vel, engaged, (t, dt));
        }
    }

    /// Updates what the person sees at session time `t`: the hands, the object, the
    /// contacts between them, and the force the person's hand exerts on each arm.
    pub(super) fn observe(&mut self, t: f64) {
        scene_view::see(
            self.cycle.plant(),
            self.object,
            &self.body_arm,
            t,
            &mut self.obs,
        );
        for (felt, arm) in self.obs.felt.iter_mut().zip(&self.arms) {
            *felt = arm.hand_force;
        }
        if let (Some(w), None) = (self.watch, self.obs.reflex) {
            self.obs.reflex = self.reflex_now(w);
        }
    }

    /// What the person sees now.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// Puts the followed object at `pos` (world, m), upright, turned by `yaw` rad about z, at
    /// rest (the experimenter's hand), and refreshes the arm states.
    pub fn place_object(&mut self, pos: Vector3<f64>, yaw: f64) -> Result<(), MjError> {
        if scene_view::place(self.cycle.plant_mut(), self.object, pos, yaw)? {
            let t = self.obs.t_s;
            self.observe(t);
        }
        Ok(())
    }
}
