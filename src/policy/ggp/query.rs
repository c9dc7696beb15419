//! The GGP's exact queries: the costs of eq. 3–6 per node, the O(n) reference scan, the
//! k-d tree for pose only, and the outward scan from the time belief for time and pose + time.

use super::{Ggp, Selection, StateKind};
use crate::policy::kdtree::dist2;

impl<const D: usize> Ggp<D> {
    pub(super) fn selection(&self, node: usize, cost: f64) -> Selection {
        // No node had a comparable cost (a NaN query): report node 0 with no correlation.
        let (node, cost) = if node == usize::MAX {
            (0, f64::INFINITY)
        } else {
            (node, cost)
        };
        Selection {
            node,
            label: self.label(node),
            cost,
            sigma: 1.0 - (-cost).exp(),
        }
    }

    #[inline]
    pub(super) fn pose_cost(&self, x: &[f64; D], i: usize) -> f64 {
        self.params
            .kernel_pose
            .cost_sq(dist2(x, &self.points[i]), self.params.lambda_pose)
    }

    /// The uncapped time cost (monotone in |t_i − t_b|).
    #[inline]
    pub(super) fn raw_time_cost(&self, t_b: f64, i: usize) -> f64 {
        self.params
            .kernel_time
            .cost((self.times[i] - t_b).abs(), self.params.lambda_time)
    }

    #[inline]
    pub(super) fn cap(&self) -> f64 {
        self.params.time_cost_cap.unwrap_or(f64::INFINITY)
    }

    #[inline]
    pub(super) fn time_cost(&self, t_b: f64, i: usize) -> f64 {
        self.raw_time_cost(t_b, i).min(self.cap())
    }

    /// The canonical cost of node i: the quantity both query paths minimise.
    #[inline]
    pub(super) fn cost(&self, x: &[f64; D], t_b: f64, i: usize) -> f64 {
        match self.params.state {
            StateKind::Pose => self.pose_cost(x, i),
            StateKind::Time => self.time_cost(t_b, i),
            StateKind::PoseTime => self.pose_cost(x, i) + self.time_cost(t_b, i),
        }
    }

    /// The reference O(n) scan: least cost, ties to the lowest index. For a pose-only GGP the
    /// comparison is on the squared distance, of which the cost is a monotone function (so the
    /// argmin is the same, and no square root is needed per node).
    pub fn query_brute(&self, x: &[f64; D], t_b: f64) -> Selection {
        if self.params.state == StateKind::Pose {
            let mut best = (usize::MAX, f64::INFINITY);
            for (i, p) in self.points.iter().enumerate() {
                let d2 = dist2(x, p);
                if d2 < best.1 || (d2 == best.1 && i < best.0) {
                    best = (i, d2);
                }
            }
            let cost = self
                .params
                .kernel_pose
                .cost_sq(best.1, self.params.lambda_pose);
            return self.selection(best.0, cost);
        }
        let mut best = (usize::MAX, f64::INFINITY);
        for i in 0..self.points.len() {
            let c = self.cost(x, t_b, i);
            if c < best.1 || (c == best.1 && i < best.0) {
                best = (i, c);
            }
        }
        self.selection(best.0, best.1)
    }

    /// The GGP query at position `x` and time belief `t_b` (ignored by a pose-only GGP,
    /// `x` ignored by a time-only one). Equal to [`Ggp::query_brute`].
    pub fn query(&self, x: &[f64; D], t_b: f64) -> Selection {
        match (self.params.state, &self.tree) {
            (StateKind::Pose, Some(tree)) if !self.is_empty() => match tree.nearest_dist2(x) {
                Some((i, d2)) => {
                    let c = self.params.kernel_pose.cost_sq(d2, self.params.lambda_pose);
                    self.selection(i, c)
                }
                None => self.selection(usize::MAX, f64::INFINITY),
            },
            _ => self.scan_from_time(x, t_b),
        }
    }

    /// Scans outward from the time belief in time order. Every node's cost is at least its
    /// time cost, which grows monotonically away from t_b, so each direction stops once the
    /// time cost alone exceeds the best total. With a cap on the time cost, the nodes whose
    /// time cost reaches the cap (outside the window around t_b) all pay exactly the cap, so
    /// the best of them is the pose-nearest one outside the window, from the k-d tree.
    pub(super) fn scan_from_time(&self, x: &[f64; D], t_b: f64) -> Selection {
        let n = self.times.len();
        let cap = self.cap();
        let start = self.times.partition_point(|&t| t < t_b);
        let mut best = (usize::MAX, f64::INFINITY);
        let consider = |i: usize, c: f64, best: &mut (usize, f64)| {
            if c < best.1 || (c == best.1 && i < best.0) {
                *best = (i, c);
            }
        };
        // Upwards from the first node at or after t_b, then downwards from the one before.
        for i in start..n {
            let tc = self.raw_time_cost(t_b, i);
            if tc > best.1 || tc >= cap {
                break;
            }
            consider(i, self.cost(x, t_b, i), &mut best);
        }
        for i in (0..start).rev() {
            let tc = self.raw_time_cost(t_b, i);
            if tc > best.1 || tc >= cap {
                break;
            }
            consider(i, self.cost(x, t_b, i), &mut best);
        }
        if cap.is_finite() && best.1 >= cap {
            // The window of nodes whose time cost is below the cap: [lo, hi).
            let hi = (start..n)
                .find(|&i| self.raw_time_cost(t_b, i) >= cap)
                .unwrap_or(n);
            let lo = (0..start)
                .rev()
                .find(|&i| self.raw_time_cost(t_b, i) >= cap)
                .map_or(0, |i| i + 1);
            let outside = match self.params.state {
                StateKind::Time => {
                    let i = if lo > 0 {
                        Some(0)
                    } else if hi < n {
                        Some(hi)
                    } else {
                        None
                    };
                    i.map(|i| (i, cap))
                }
                _ => self.tree.as_ref().and_then(|tree| {
                    tree.nearest_outside(
                        x,
                        self.params.kernel_pose,
                        self.params.lambda_pose,
                        lo,
                        hi,
                    )
                    .map(|(i, pose)| (i, pose + cap))
                }),
            };
            if let Some((i, c)) = outside {
                consider(i, c, &mut best);
            }
        }
        self.selection(best.0, best.1)
    }

    /// The node whose time is nearest to `t` (the earlier on a tie).
    pub(super) fn nearest_index(&self, t: f64) -> usize {
        let k = self.times.partition_point(|&ti| ti < t);
        if k == 0 {
            0
        } else if k >= self.times.len() {
            self.times.len() - 1
        } else if (self.times[k] - t) < (t - self.times[k - 1]) {
            k
        } else {
            k - 1
        }
    }
}
