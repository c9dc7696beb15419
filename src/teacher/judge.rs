//! How a person judges an execution, from what they watched ([`Observation`]s) and their intent
//! (where the object should end): was the object lifted, did it slip in the grasp or drop, did
//! it end upright within reach of the target, did the hands arrive at it together. Nothing here
//! reads the robot's policy.

use nalgebra::Vector3;

use super::observation::{ObjectView, Observation};

/// What a person counts as success, and what as the arms being out of step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Where the object should end, world frame, m (the person's intent).
    pub target: Vector3<f64>,
    /// It succeeds within this distance of the target, m (5 cm, our choice: the paper
    /// reports placements, not a radius).
    pub radius_m: f64,
    /// ... and tilted less than this from upright, rad (10°, issue 15).
    pub tilt_max_rad: f64,
    /// The task lifts the object at least this high, m.
    pub lift_min_m: f64,
    /// It must not slip down in the grasp by more than this, m (1 cm, issue 15).
    pub slip_max_m: f64,
    /// When the task needs every hand on the object (the crate), they must arrive within
    /// this time of each other, s; `None`: the hands work one after the other.
    pub step_tolerance_s: Option<f64>,
    /// A hand "arrives" at the object within this distance of its surface, m.
    pub arrive_m: f64,
}

/// With `step_tolerance_s`, the hands are also out of step when, while both hold the lifted
/// object, one moves this far ahead of the other from where they were when both had it, m
/// (across the line between them: along it, a squeeze).
pub const DRIFT_MAX_M: f64 = 0.03;

/// How far the pair of hands `r` (one minus the other) has moved from `r0` across the line
/// between them, m: one hand ahead of, or above, the other.
pub fn pair_drift(r: &Vector3<f64>, r0: &Vector3<f64>) -> f64 {
    let e = r - r0;
    match r0.try_normalize(1e-9) {
        Some(u) => (e - u * e.dot(&u)).norm(),
        None => e.norm(),
    }
}

/// Why a person says an execution failed, in the order they notice it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Failure {
    /// The hands arrived at the object too far apart in time (or one never did).
    OutOfStep,
    /// The object never came up as high as the task lifts it.
    NotLifted,
    /// It fell: no hand held it while it dropped.
    Dropped,
    /// It slid down in the grasp.
    Slipped,
    /// It ended too far from the target.
    OffTarget,
    /// It ended tilted.
    Tilted,
}

impl Failure {
    /// The failure's name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Failure::OutOfStep => "out_of_step",
            Failure::NotLifted => "not_lifted",
            Failure::Dropped => "dropped",
            Failure::Slipped => "slipped",
            Failure::OffTarget => "off_target",
            Failure::Tilted => "tilted",
        }
    }
}

/// The failures' names joined by `+` ("" for none).
pub fn failure_names(failures: &[Failure]) -> String {
    failures
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join("+")
}

/// A person's judgement of one execution and the measurements behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Where the object ended, world frame, m.
    pub final_pos: Vector3<f64>,
    /// Its distance from the target, m.
    pub error_m: f64,
    /// Its final tilt from upright, rad.
    pub tilt_rad: f64,
    /// How high it was lifted above its start, m.
    pub max_lift_m: f64,
    /// How far it slid down relative to the hands holding it (along its own vertical axis:
    /// a turn in the grasp is its tilt, not a slip), m.
    pub max_slip_m: f64,
    /// Per arm: when its hand first arrived at the object, s.
    pub arrived_s: Vec<Option<f64>>,
    /// Right minus left arrival time, s (two arms that both arrived).
    pub arrival_gap_s: Option<f64>,
    /// How far below the object's centre the hands arrived, mean over the arms that did, m.
    pub arrival_below_m: Option<f64>,
    /// Where the object's centre was, horizontally, from the middle of the hands where they
    /// met it (world x, y, m; the mean over the arms that arrived of centre minus hand): the
    /// offset along the plates that a person sees when the plates close off the centre.
    pub arrival_offset_m: Option<[f64; 2]>,
    /// Largest drift of one hand ahead of the other while both held the lifted object, m.
    pub max_drift_m: f64,
    /// What failed (empty: success).
    pub failures: Vec<Failure>,
    /// When the person stopped watching, s.
    pub duration_s: f64,
}

impl Verdict {
    /// Whether the execution succeeded.
    pub fn success(&self) -> bool {
        self.failures.is_empty()
    }

    /// Whether it failed in this way.
    pub fn failed(&self, f: Failure) -> bool {
        self.failures.contains(&f)
    }

    /// Whether the object ended within `radius_m` of `reference`, upright within `tilt_max`.
    pub fn near(&self, reference: &Vector3<f64>, radius_m: f64, tilt_max: f64) -> bool {
        (self.final_pos - reference).norm() < radius_m && self.tilt_rad < tilt_max
    }
}

/// Watches an execution as a person does and judges it at the end.
#[derive(Debug, Clone)]
pub struct TaskJudge {
    criteria: Criteria,
    start: Option<Vector3<f64>>,
    last: Option<ObjectView>,
    max_lift: f64,
    max_slip: f64,
    /// The touching set and the mean height of those hands in the object's frame when the
    /// grasp was first seen lifted.
    grip: Option<(Vec<bool>, f64)>,
    dropped: bool,
    arrived: Vec<Option<f64>>,
    /// Per arm: the object's centre height minus the hand's when it arrived, m.
    below: Vec<Option<f64>>,
    /// Per arm: the object's centre minus the hand's position, horizontally, when it arrived.
    offset: Vec<Option<[f64; 2]>>,
    /// Left minus right hand position when both first held the object, m.
    pair: Option<Vector3<f64>>,
    max_drift: f64,
    t: f64,
}

/// Speed above which a person sees an unheld object as falling, m/s.
const FALLING_M_PER_S: f64 = 0.3;
/// The object counts as lifted this far above its start, m.
const LIFTED_M: f64 = 0.02;

impl TaskJudge {
    /// A judge with `criteria` for `arms` arms.
    pub fn new(criteria: Criteria, arms: usize) -> TaskJudge {
        TaskJudge {
            criteria,
            start: None,
            last: None,
            max_lift: 0.0,
            max_slip: 0.0,
            grip: None,
            dropped: false,
            arrived: vec![None; arms],
            below: vec![None; arms],
            offset: vec![None; arms],
            pair: None,
            max_drift: 0.0,
            t: 0.0,
        }
    }

    /// The criteria.
    pub fn criteria(&self) -> &Criteria {
        &self.criteria
    }

    /// Takes in one observation.
    pub fn observe(&mut self, obs: &Observation) {
        self.t = obs.t_s;
        let Some(o) = obs.object else {
            return;
        };
        let start = *self.start.get_or_insert(o.pos);
        self.last = Some(o);
        let lift = o.pos.z - start.z;
        self.max_lift = self.max_lift.max(lift);
        for (i, h) in obs.hands.iter().enumerate() {
            if self.arrived[i].is_none() && surface_distance(&o, &h.pos) < self.criteria.arrive_m {
                self.arrived[i] = Some(obs.t_s);
                self.below[i] = Some(o.pos.z - h.pos.z);
                self.offset[i] = Some([o.pos.x - h.pos.x, o.pos.y - h.pos.y]);
            }
        }
        // The hands holding it: how many, and the sum of their heights in the object's own
        // frame (how far up its faces they hold it: a person sees the object slide down
        // between the hands, and a turn of the object in the grasp is a tilt, not a slip; no
        // allocation: this runs every control step).
        let down = o.rot.inverse();
        let (holding, z_sum) = obs
            .hands
            .iter()
            .zip(&obs.touching)
            .filter(|(_, &t)| t)
            .fold((0usize, 0.0), |(n, z), (h, _)| {
                (n + 1, z + (down * (h.pos - o.pos)).z)
            });
        if lift > LIFTED_M && holding > 0 {
            let up_faces = z_sum / holding as f64;
            match &self.grip {
                Some((set, z0)) if *set == obs.touching => {
                    self.max_slip = self.max_slip.max(up_faces - z0);
                }
                _ => self.grip = Some((obs.touching.clone(), up_faces)),
            }
        } else if lift <= LIFTED_M {
            self.grip = None;
        }
        if obs.hands.len() == 2 && holding == 2 {
            let r = obs.hands[0].pos - obs.hands[1].pos;
            let r0 = *self.pair.get_or_insert(r);
            if lift > LIFTED_M {
                self.max_drift = self.max_drift.max(pair_drift(&r, &r0));
            }
        }
        if lift > LIFTED_M && holding == 0 && o.vel.z < -FALLING_M_PER_S {
            self.dropped = true;
        }
    }

    /// The judgement of what was seen so far.
    pub fn verdict(&self) -> Verdict {
        let c = &self.criteria;
        let o = self.last.unwrap_or_default();
        let error_m = (o.pos - c.target).norm();
        let tilt = o.tilt();
        let arrival_gap_s = match self.arrived.as_slice() {
            [Some(l), Some(r)] => Some(r - l),
            _ => None,
        };
        let below: Vec<f64> = self.below.iter().flatten().copied().collect();
        let arrival_below_m =
            (!below.is_empty()).then(|| below.iter().sum::<f64>() / below.len() as f64);
        let offsets: Vec<[f64; 2]> = self.offset.iter().flatten().copied().collect();
        let arrival_offset_m = (!offsets.is_empty()).then(|| {
            let n = offsets.len() as f64;
            [0, 1].map(|k| offsets.iter().map(|o| o[k]).sum::<f64>() / n)
        });
        let mut failures = Vec::new();
        if let Some(tol) = c.step_tolerance_s {
            if arrival_gap_s.is_none_or(|g| g.abs() > tol) || self.max_drift > DRIFT_MAX_M {
                failures.push(Failure::OutOfStep);
            }
        }
        if self.max_lift < c.lift_min_m {
            failures.push(Failure::NotLifted);
        }
        if self.dropped {
            failures.push(Failure::Dropped);
        }
        if self.max_slip > c.slip_max_m {
            failures.push(Failure::Slipped);
        }
        if error_m >= c.radius_m {
            failures.push(Failure::OffTarget);
        }
        if tilt >= c.tilt_max_rad {
            failures.push(Failure::Tilted);
        }
        Verdict {
            final_pos: o.pos,
            error_m,
            tilt_rad: tilt,
            max_lift_m: self.max_lift,
            max_slip_m: self.max_slip,
            arrived_s: self.arrived.clone(),
            arrival_gap_s,
            arrival_below_m,
            arrival_offset_m,
            max_drift_m: self.max_drift,
            failures,
            duration_s: self.t,
        }
    }
}

/// Distance from `p` to the surface of the box `o` (0 inside), m.
pub fn surface_distance(o: &ObjectView, p: &Vector3<f64>) -> f64 {
    let local = o.rot.inverse() * (p - o.pos);
    Vector3::from_fn(|k, _| (local[k].abs() - o.half[k]).max(0.0)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teacher::HandView;

    fn criteria() -> Criteria {
        Criteria {
            target: Vector3::new(0.5, 0.0, 0.1),
            radius_m: 0.05,
            tilt_max_rad: 10f64.to_radians(),
            lift_min_m: 0.1,
            slip_max_m: 0.01,
            step_tolerance_s: Some(0.2),
            arrive_m: 0.01,
        }
    }

    fn seen(t: f64, obj: Vector3<f64>, hands: [Vector3<f64>; 2], touching: bool) -> Observation {
        Observation {
            t_s: t,
            hands: hands
                .iter()
                .map(|&pos| HandView {
                    pos,
                    ..HandView::default()
                })
                .collect(),
            object: Some(ObjectView {
                pos: obj,
                half: [0.1, 0.1, 0.1],
                ..ObjectView::default()
            }),
            touching: vec![touching; 2],
            felt: vec![Vector3::zeros(); 2],
            reflex: None,
        }
    }

    #[test]
    fn a_lift_and_place_together_succeeds_and_a_late_hand_is_out_of_step() {
        let y = |s: f64| Vector3::new(0.0, s * 0.1, 0.1);
        let mut j = TaskJudge::new(criteria(), 2);
        j.observe(&seen(
            0.0,
            Vector3::new(0.0, 0.0, 0.1),
            [y(-3.0), y(3.0)],
            false,
        ));
        j.observe(&seen(
            1.0,
            Vector3::new(0.0, 0.0, 0.1),
            [y(-1.0), y(1.0)],
            true,
        ));
        let up = Vector3::new(0.0, 0.0, 0.25);
        j.observe(&seen(
            2.0,
            up,
            [
                up - Vector3::new(0.0, 0.1, 0.0),
                up + Vector3::new(0.0, 0.1, 0.0),
            ],
            true,
        ));
        j.observe(&seen(
            3.0,
            Vector3::new(0.5, 0.0, 0.11),
            [y(-3.0), y(3.0)],
            false,
        ));
        let v = j.verdict();
        assert!(v.success(), "{:?}", v.failures);
        assert_eq!(v.arrival_gap_s, Some(0.0));

        let mut j = TaskJudge::new(criteria(), 2);
        j.observe(&seen(
            1.0,
            Vector3::new(0.0, 0.0, 0.1),
            [y(-1.0), y(3.0)],
            false,
        ));
        j.observe(&seen(
            1.5,
            Vector3::new(0.0, 0.0, 0.1),
            [y(-1.0), y(1.0)],
            false,
        ));
        let v = j.verdict();
        assert_eq!(v.arrival_gap_s, Some(0.5));
        assert_eq!(
            v.failures,
            vec![Failure::OutOfStep, Failure::NotLifted, Failure::OffTarget]
        );
    }

    #[test]
    fn sliding_down_between_the_hands_is_a_slip_and_falling_unheld_a_drop() {
        let mut j = TaskJudge::new(criteria(), 2);
        let hands = |z: f64| [Vector3::new(0.0, -0.1, z), Vector3::new(0.0, 0.1, z)];
        j.observe(&seen(0.0, Vector3::new(0.0, 0.0, 0.1), hands(0.1), true));
        j.observe(&seen(1.0, Vector3::new(0.0, 0.0, 0.2), hands(0.2), true));
        // The hands go up 10 cm more, the object only 8.
        j.observe(&seen(2.0, Vector3::new(0.0, 0.0, 0.28), hands(0.3), true));
        let v = j.verdict();
        assert!((v.max_slip_m - 0.02).abs() < 1e-12);
        assert!(v.failed(Failure::Slipped) && !v.failed(Failure::Dropped));
        let mut falling = seen(2.1, Vector3::new(0.0, 0.0, 0.2), hands(0.3), false);
        falling.object.as_mut().expect("set").vel.z = -1.0;
        j.observe(&falling);
        assert!(j.verdict().failed(Failure::Dropped));
    }

    #[test]
    fn an_object_turning_in_the_grasp_is_a_tilt_not_a_slip() {
        let mut j = TaskJudge::new(criteria(), 2);
        let hands = |z: f64| [Vector3::new(0.0, -0.1, z), Vector3::new(0.0, 0.1, z)];
        j.observe(&seen(0.0, Vector3::new(0.0, 0.0, 0.1), hands(0.05), true));
        j.observe(&seen(1.0, Vector3::new(0.0, 0.0, 0.2), hands(0.15), true));
        // Held 5 cm below its centre, it swings 30° about the line between the hands: its
        // centre rises relative to them (2 cm on the world's z), but it has not slid.
        let mut turned = seen(2.0, Vector3::new(0.0, 0.0, 0.0), hands(0.25), true);
        let q = nalgebra::UnitQuaternion::from_euler_angles(0.0, 30f64.to_radians(), 0.0);
        let o = turned.object.as_mut().expect("set");
        o.rot = q;
        o.pos = Vector3::new(0.0, 0.0, 0.25) + q * Vector3::new(0.0, 0.0, 0.05);
        j.observe(&turned);
        let v = j.verdict();
        assert!(v.max_slip_m.abs() < 1e-12, "slip {}", v.max_slip_m);
        assert!(v.failed(Failure::Tilted) && !v.failed(Failure::Slipped));
    }

    #[test]
    fn surface_distance_is_zero_inside_and_euclidean_outside() {
        let o = ObjectView {
            half: [0.1, 0.2, 0.3],
            ..ObjectView::default()
        };
        assert_eq!(surface_distance(&o, &Vector3::new(0.05, 0.1, 0.2)), 0.0);
        assert!((surface_distance(&o, &Vector3::new(0.13, 0.24, 0.0)) - 0.05).abs() < 1e-12);
    }
}
