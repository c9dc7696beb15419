//! What the studio records: both arms sampled at the recording rate in their base frames
//! ([`Recorder`]), and an execution in progress with the recording of what the arms did in it.

use nalgebra::Isometry3;

use crate::policy::{ArmDemo, Demonstration, Recording};
use crate::robot::{quat_wxyz, Side};

/// A recording in progress: both arms at the recording rate, base frames.
#[derive(Debug, Clone)]
pub struct Recorder {
    /// Simulation time of the first sample (None: nothing recorded yet), s.
    start_s: Option<f64>,
    /// When the next sample is due, s.
    pub(super) next_s: f64,
    /// Time between two samples, s.
    pub(super) period_s: f64,
    arms: Vec<(Side, ArmDemo)>,
}

impl Recorder {
    pub(super) fn new(sides: &[Side], now: f64, rate_hz: f64) -> Recorder {
        let empty = || {
            let mut d = Demonstration::new(Vec::new(), Vec::new());
            d.orientations = Some(Vec::new());
            d.gripper = Some(Vec::new());
            d
        };
        Recorder {
            start_s: None,
            next_s: now,
            period_s: 1.0 / rate_hz,
            arms: sides.iter().map(|&s| (s, empty())).collect(),
        }
    }

    /// Samples recorded so far.
    pub fn len(&self) -> usize {
        self.arms.first().map_or(0, |(_, d)| d.len())
    }

    pub(super) fn push(&mut self, i: usize, t: f64, local: &Isometry3<f64>, gripper: f64) {
        let start = *self.start_s.get_or_insert(t);
        let demo = &mut self.arms[i].1;
        // Sample times from 0 at the first sample, at the control step's 1 ms resolution.
        demo.times
            .push(crate::execution::log::at_resolution(t - start, 3));
        demo.positions.push(local.translation.vector.into());
        if let Some(o) = demo.orientations.as_mut() {
            // Keep the quaternions continuous (q and −q are one rotation).
            let mut q = quat_wxyz(&local.rotation);
            if let Some(prev) = o.last() {
                if (0..4).map(|k| q[k] * prev[k]).sum::<f64>() < 0.0 {
                    q = q.map(|v| -v);
                }
            }
            o.push(q);
        }
        if let Some(g) = demo.gripper.as_mut() {
            g.push(gripper);
        }
    }

    /// The recording, both arms.
    pub fn recording(&self) -> Recording {
        Recording {
            arms: self.arms.clone(),
        }
    }

    /// How far each arm's end-effector travelled from its first sample, at most, m.
    pub(super) fn travel(&self) -> Vec<f64> {
        self.arms
            .iter()
            .map(|(_, d)| {
                let Some(first) = d.positions.first() else {
                    return 0.0;
                };
                d.positions
                    .iter()
                    .map(|p| {
                        (0..3)
                            .map(|k| (p[k] - first[k]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}

/// An execution in progress.
#[derive(Debug, Clone)]
pub(super) struct Execution {
    /// Simulation time when the policies started (None: still approaching their starts).
    pub(super) started_s: Option<f64>,
    /// When the approach began, s.
    pub(super) approach_since_s: f64,
    /// Which arms were dragged while the policies ran (an interactive correction).
    pub(super) dragged: Vec<bool>,
    /// What the arms did while the policies ran.
    pub(super) recorder: Recorder,
}
