//! [`Observation`]: everything the simulated person knows at an instant, and nothing else.
//! It is what a person beside the robots has: the poses and velocities of the robot's hands
//! and of the objects in view, which of them touch, the force the person's own hand exerts on
//! each arm (and so feels), and the time. The robot's policy (its goal, time belief, σ, β) is
//! not in it, nor any recording of a run: the teacher is given this type and no other, so the
//! compiler keeps it honest.

use nalgebra::{UnitQuaternion, Vector3};

/// What a person sees of one of the robot's hands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandView {
    /// Position of the tool centre point, world frame, m.
    pub pos: Vector3<f64>,
    /// Orientation (w, x, y, z).
    pub rot: UnitQuaternion<f64>,
    /// Velocity, m/s.
    pub vel: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
}

impl Default for HandView {
    fn default() -> HandView {
        HandView {
            pos: Vector3::zeros(),
            rot: UnitQuaternion::identity(),
            vel: Vector3::zeros(),
            omega: Vector3::zeros(),
        }
    }
}

/// What a person sees of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectView {
    /// Centre, world frame, m.
    pub pos: Vector3<f64>,
    /// Orientation (w, x, y, z).
    pub rot: UnitQuaternion<f64>,
    /// Velocity of the centre, m/s.
    pub vel: Vector3<f64>,
    /// Half-sizes of the box, m (a person sees its size).
    pub half: [f64; 3],
}

impl Default for ObjectView {
    fn default() -> ObjectView {
        ObjectView {
            pos: Vector3::zeros(),
            rot: UnitQuaternion::identity(),
            vel: Vector3::zeros(),
            half: [0.0; 3],
        }
    }
}

impl ObjectView {
    /// Its tilt from upright, rad: the angle between its z axis and the world's.
    pub fn tilt(&self) -> f64 {
        let z = self.rot * Vector3::z();
        z.z.clamp(-1.0, 1.0).acos()
    }
}

/// A safety reflex of the robot, as a person sees it: the arm locks and its status light
/// turns red (the Panda's firmware stops the robot on a self-collision or at a joint limit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reflex {
    /// Two bodies of the robot touched (the two arms, or an arm with itself).
    SelfCollision,
    /// A joint came within the watched margin of its range.
    JointLimit,
}

impl Reflex {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Reflex::SelfCollision => "self_collision",
            Reflex::JointLimit => "joint_limit",
        }
    }
}

/// What the person knows at one instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observation {
    /// Session time, s.
    pub t_s: f64,
    /// Per arm, in session order: its hand.
    pub hands: Vec<HandView>,
    /// The object the session follows, if any.
    pub object: Option<ObjectView>,
    /// Per arm: whether it touches the object.
    pub touching: Vec<bool>,
    /// Per arm: the force the person's hand exerts on it (and so feels), N.
    pub felt: Vec<Vector3<f64>>,
    /// The robot's safety reflex, once it has stopped the robot (None in sessions that do not
    /// watch for it: the execution floor's `Session::watch_safety` turns the watch on).
    pub reflex: Option<Reflex>,
}

impl Observation {
    /// Empty views for `arms` arms.
    pub fn for_arms(arms: usize) -> Observation {
        Observation {
            t_s: 0.0,
            hands: vec![HandView::default(); arms],
            object: None,
            touching: vec![false; arms],
            felt: vec![Vector3::zeros(); arms],
            reflex: None,
        }
    }

    /// Makes this a copy of `other`, reusing this one's storage (no allocation once the
    /// sizes match).
    pub fn copy_from(&mut self, other: &Observation) {
        self.t_s = other.t_s;
        self.hands.clone_from(&other.hands);
        self.object = other.object;
        self.touching.clone_from(&other.touching);
        self.felt.clone_from(&other.felt);
        self.reflex = other.reflex;
    }

    /// Whether every hand moves slower than `speed` m/s.
    pub fn hands_at_rest(&self, speed: f64) -> bool {
        self.hands.iter().all(|h| h.vel.norm() < speed)
    }
}

/// For the teacher's unit tests: two hands at `left` and `right` (world, m) moving at `vel`
/// (m/s), beside a 0.2 m cube centred at (0, 0, 0.1) at time `t` (s); nothing touched or felt.
#[cfg(test)]
pub(crate) fn two_hands_at(
    t: f64,
    left: Vector3<f64>,
    right: Vector3<f64>,
    vel: Vector3<f64>,
) -> Observation {
    let hand = |pos| HandView {
        pos,
        vel,
        ..HandView::default()
    };
    Observation {
        t_s: t,
        hands: vec![hand(left), hand(right)],
        object: Some(ObjectView {
            pos: Vector3::new(0.0, 0.0, 0.1),
            half: [0.1, 0.1, 0.1],
            ..ObjectView::default()
        }),
        touching: vec![false; 2],
        felt: vec![Vector3::zeros(); 2],
        reflex: None,
    }
}

/// [`two_hands_at`] with the hands at rest at y = `left_y` and `right_y`, 0.1 m up.
#[cfg(test)]
pub(crate) fn two_hands_beside(t: f64, left_y: f64, right_y: f64) -> Observation {
    let at = |y| Vector3::new(0.0, y, 0.1);
    two_hands_at(t, at(left_y), at(right_y), Vector3::zeros())
}
