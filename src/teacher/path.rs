//! How a person's hand moves along an intended path: [`Waypoint`]s timed by minimum jerk
//! (Flash & Hogan 1985) at the hand's speed.

use nalgebra::{UnitQuaternion, Vector3};

/// A point of an intended path, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Position, m.
    pub pos: Vector3<f64>,
    /// The orientation the hand holds there (None: keep the current one).
    pub rot: Option<UnitQuaternion<f64>>,
}

/// The minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ on u ∈ [0, 1] (Flash & Hogan 1985).
pub fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A waypoint path timed by minimum jerk on every segment at the hand's speed.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    points: Vec<Waypoint>,
    /// Cumulative arrival time at each waypoint, s.
    arrival: Vec<f64>,
}

impl TimedPath {
    /// Segment durations are distance / speed, with at least `min_segment_s`.
    pub fn new(points: Vec<Waypoint>, speed: f64, min_segment_s: f64) -> TimedPath {
        let mut arrival = vec![0.0];
        for w in points.windows(2) {
            // A minimum-jerk segment peaks at 1.875× its mean speed; keep the mean at `speed`.
            let d = (w[1].pos - w[0].pos).norm();
            let t = (d / speed.max(1e-6)).max(min_segment_s);
            arrival.push(arrival.last().copied().unwrap_or(0.0) + t);
        }
        TimedPath { points, arrival }
    }

    /// Arrival time at the last waypoint, s.
    pub fn duration(&self) -> f64 {
        self.arrival.last().copied().unwrap_or(0.0)
    }

    /// The hand's target at time `t` since the path started.
    pub fn at(&self, t: f64) -> Waypoint {
        let n = self.points.len();
        if n == 0 {
            return Waypoint {
                pos: Vector3::zeros(),
                rot: None,
            };
        }
        if t >= self.duration() || n == 1 {
            return self.points[n - 1];
        }
        let k = self
            .arrival
            .partition_point(|&a| a <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (a, b) = (self.points[k], self.points[k + 1]);
        let span = (self.arrival[k + 1] - self.arrival[k]).max(1e-9);
        let s = min_jerk((t - self.arrival[k]) / span);
        let rot = match (a.rot, b.rot) {
            (Some(ra), Some(rb)) => Some(ra.slerp(&rb, s)),
            (r, None) | (None, r) => r,
        };
        Waypoint {
            pos: a.pos + (b.pos - a.pos) * s,
            rot,
        }
    }
}
