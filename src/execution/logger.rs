//! When the session logs, and what it keeps: the per-arm rows ([`LogRow`]) and the scene's full
//! `qpos` at the same instants ([`QposFrame`]), with each arm's orientation kept sign-continuous.

use super::log::{same_hemisphere, LogRow};
use super::replay::QposFrame;

/// Decides when to log and keeps the rows, and the scene's full `qpos` at the same instants
/// (for replays).
pub(super) struct Logger {
    pub(super) rows: Vec<LogRow>,
    pub(super) frames: Vec<QposFrame>,
    every: usize,
    count: usize,
    /// Each arm's last logged orientation (by session index), for [`Logger::continuous`].
    last_quat: Vec<Option<[f64; 4]>>,
}

impl Logger {
    pub(super) fn new(log_rate_hz: f64, dt: f64) -> Logger {
        Logger {
            rows: Vec::new(),
            frames: Vec::new(),
            every: ((1.0 / log_rate_hz) / dt).round().max(1.0) as usize,
            count: 0,
            last_quat: Vec::new(),
        }
    }

    /// Arm `arm`'s orientation `q` (w ≥ 0) in the hemisphere of its last logged one, which it
    /// becomes: the log stays sign-continuous (its first row keeps w ≥ 0).
    pub(super) fn continuous(&mut self, arm: usize, q: [f64; 4]) -> [f64; 4] {
        if self.last_quat.len() <= arm {
            self.last_quat.resize(arm + 1, None);
        }
        let q = match &self.last_quat[arm] {
            Some(prev) => same_hemisphere(q, prev),
            None => q,
        };
        self.last_quat[arm] = Some(q);
        q
    }

    /// Counts one control step; true every `every` steps.
    pub(super) fn due(&mut self) -> bool {
        self.count += 1;
        self.count.is_multiple_of(self.every)
    }
}
