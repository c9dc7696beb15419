//! The Graph Gaussian Process movement primitive (paper §III, eq. 3–6).
//!
//! The nodes are the demonstration's samples; the label of node i is sample i + 1 (the last
//! node is its own label, the goal). The saturated kernel correlates a query only with its
//! most correlated node, so the posterior mean is that node's label and σ = 1 − k_max
//! (eq. 6 with a normalised kernel). Three states are supported: pose only, time only, and
//! pose + time belief, the last with the product kernel k_x · k_t.
//!
//! Queries are exact and fast: pose-only uses a k-d tree; time and pose + time exploit the
//! time ordering, scanning outward from the time belief until the time cost alone exceeds the
//! best total cost. `query_brute` is the O(n) reference both must equal, ties included.

mod params;
mod query;

pub use params::{BeliefUpdate, GgpError, GgpParams, StateKind};

use super::kdtree::KdTree;

/// The result of one query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// The most correlated node.
    pub node: usize,
    /// Its label: the next node (the goal), or itself at the end.
    pub label: usize,
    /// −ln k_max.
    pub cost: f64,
    /// σ = 1 − k_max ∈ [0, 1].
    pub sigma: f64,
}

/// A GGP over positions in D dimensions with timestamps.
#[derive(Debug, Clone)]
pub struct Ggp<const D: usize> {
    params: GgpParams,
    points: Vec<[f64; D]>,
    times: Vec<f64>,
    tree: Option<KdTree<D>>,
}

impl<const D: usize> Ggp<D> {
    /// A GGP whose nodes are `points` at `times` (s), checked: finite, as many times as points,
    /// times non-decreasing, positive length scales.
    pub fn new(
        points: Vec<[f64; D]>,
        times: Vec<f64>,
        params: GgpParams,
    ) -> Result<Self, GgpError> {
        if points.is_empty() {
            return Err(GgpError::Empty);
        }
        if points.len() != times.len() {
            return Err(GgpError::SizeMismatch {
                points: points.len(),
                times: times.len(),
            });
        }
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(params.lambda_pose) || !ok(params.lambda_time) {
            return Err(GgpError::BadLengthScale {
                lambda_pose: params.lambda_pose,
                lambda_time: params.lambda_time,
            });
        }
        for (i, t) in times.iter().enumerate() {
            if !t.is_finite() || (i > 0 && *t < times[i - 1]) {
                return Err(GgpError::BadTime { index: i });
            }
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(GgpError::BadPosition { index: i });
        }
        // The tree serves pose-only queries, and pose + time ones when the time cost is capped
        // (then a node far in time can win on pose alone).
        let needs_tree = params.state == StateKind::Pose
            || (params.state == StateKind::PoseTime && params.time_cost_cap.is_some());
        let tree = needs_tree.then(|| KdTree::new(&points));
        Ok(Ggp {
            params,
            points,
            times,
            tree,
        })
    }

    /// The hyper-parameters it was built with.
    pub fn params(&self) -> &GgpParams {
        &self.params
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: [`Ggp::new`] refuses an empty demonstration.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The node positions, in the demonstration's length unit.
    pub fn points(&self) -> &[[f64; D]] {
        &self.points
    }

    /// The node timestamps, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// σ_th, eq. 15's threshold: as set, or σ at distance λ for the kernel.
    pub fn sigma_threshold(&self) -> f64 {
        self.params
            .sigma_threshold
            .unwrap_or_else(|| match self.params.state {
                StateKind::Time => self.params.kernel_time.sigma_threshold(),
                _ => self.params.kernel_pose.sigma_threshold(),
            })
    }

    /// The label (goal) of a node: `lookahead` nodes on, at most the last.
    fn label(&self, node: usize) -> usize {
        (node + self.params.lookahead.max(1)).min(self.points.len() - 1)
    }

    /// Whether a selection's label is the last node (the demonstration's end).
    pub fn at_end(&self, sel: &Selection) -> bool {
        sel.label + 1 >= self.points.len()
    }

    /// One policy step (paper §III-D, Algorithm 1): select the node most correlated with the
    /// state (x, t_b), take its label as the goal, and move the time belief to the goal's
    /// time (t_b ← t of the selected label). The one place the time belief advances, for the
    /// robot's arm policies and the 2-D rollouts alike.
    ///
    /// With [`BeliefUpdate::OneSample`] (the authors' code) the belief instead moves one
    /// sample towards the selected node while σ is below its threshold, and jumps to the
    /// node's time when σ is above it.
    pub fn step(&self, x: &[f64; D], time_belief: &mut f64) -> Selection {
        match self.params.belief_update {
            BeliefUpdate::GoalTime => {
                let sel = self.query(x, *time_belief);
                *time_belief = self.label_time(&sel);
                sel
            }
            BeliefUpdate::OneSample => {
                // The authors' kernel is centred `lookahead` samples after the belief μ; μ then
                // moves one sample towards the most correlated node, or jumps there when σ is
                // above its threshold; the attractor is the node `lookahead` samples after the
                // new μ (SIMPLe `panda.py` at bcd86cb, `GGP()`: i = min(μ + 3, N − 1)), not
                // after the most correlated node: an arm held on its path keeps an attractor
                // that runs ahead of it only until the pose term stops the belief.
                let here = self.nearest_index(*time_belief);
                let last = self.times.len() - 1;
                let centre = (here + self.params.lookahead).min(last);
                let sel = self.query(x, self.times[centre]);
                let next = if sel.sigma > self.sigma_threshold() {
                    sel.node
                } else {
                    match sel.node.cmp(&here) {
                        std::cmp::Ordering::Greater => here + 1,
                        std::cmp::Ordering::Less => here - 1,
                        std::cmp::Ordering::Equal => here,
                    }
                };
                *time_belief = self.times[next];
                Selection {
                    label: self.label(next),
                    ..sel
                }
            }
        }
    }

    /// The time of a selection's label: the new time belief (t_b ← time of the selected goal).
    pub fn label_time(&self, sel: &Selection) -> f64 {
        self.times[sel.label]
    }

    /// The position of a selection's label: the GGP's mean, the attractor.
    pub fn label_point(&self, sel: &Selection) -> [f64; D] {
        self.points[sel.label]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Ggp<2> {
        let pts = (0..n).map(|i| [i as f64 * 0.01, 0.0]).collect();
        let ts = (0..n).map(|i| i as f64 / 30.0).collect();
        Ggp::new(pts, ts, GgpParams::default()).unwrap()
    }

    #[test]
    fn mean_is_the_next_node_and_sigma_grows_with_distance() {
        let g = line(50);
        let s = g.query(&[0.10, 0.0], g.times()[10]);
        assert_eq!((s.node, s.label), (10, 11));
        assert!(s.sigma.abs() < 1e-12);
        // At distance λ from the trajectory (same time), σ is the threshold.
        let s = g.query(&[0.10, 0.05], g.times()[10]);
        assert_eq!(s.node, 10);
        assert!((s.sigma - g.sigma_threshold()).abs() < 1e-12);
        // A NaN query does not panic: no correlation at all.
        let s = g.query(&[f64::NAN, 0.0], f64::NAN);
        assert_eq!((s.node, s.sigma), (0, 1.0));
        // The end is its own goal.
        let s = g.query(&[0.49, 0.0], g.times()[49]);
        assert_eq!((s.node, s.label), (49, 49));
        assert!(s.sigma < 1.0);
    }

    #[test]
    fn held_on_its_path_the_authors_ggp_keeps_sigma_low_and_its_attractor_about_lambda_ahead() {
        // Nodes 1 cm apart at 30 Hz; the hand held at node 10. The authors' belief runs ahead
        // one sample per step while the attractor (3 samples after it) is nearer than λ_x:
        // node c costs 0.2 (c − 10) at the kernel's centre, node 10 costs 1 (the time term at
        // its clip), so it stops with the attractor at node 15, 5 cm ahead; σ never passes
        // 1 − e⁻² (β = 1). Dragged 30 cm off, σ passes it and the belief jumps.
        let pts = (0..50).map(|i| [i as f64 * 0.01, 0.0]).collect();
        let ts = (0..50).map(|i| i as f64 / 30.0).collect();
        let g = Ggp::new(pts, ts, GgpParams::authors_code()).unwrap();
        let mut tb = g.times()[10];
        let mut sel = g.step(&[0.10, 0.0], &mut tb);
        let th = g.sigma_threshold();
        for _ in 0..100 {
            sel = g.step(&[0.10, 0.0], &mut tb);
            assert!(sel.sigma <= th, "σ {} above {th}", sel.sigma);
        }
        // (At μ = 12 nodes 10 and 15 cost the same, up to rounding: μ goes back and forth
        // between 12 and its neighbour.)
        assert!(
            (14..=16).contains(&sel.label),
            "the attractor is node {}",
            sel.label
        );
        assert!(
            [11, 12, 13]
                .iter()
                .any(|&k| (tb - g.times()[k]).abs() < 1e-12),
            "the belief is at {tb} s"
        );
        let far = g.step(&[0.40, 0.30], &mut tb);
        assert!(far.sigma > th);
        assert!((tb - g.times()[far.node]).abs() < 1e-12 && far.node == 40);
    }

    #[test]
    fn bad_input_is_rejected() {
        let p = GgpParams::default();
        assert_eq!(
            Ggp::<2>::new(vec![], vec![], p).unwrap_err(),
            GgpError::Empty
        );
        assert!(matches!(
            Ggp::new(vec![[0.0, 0.0]; 2], vec![1.0, 0.5], p),
            Err(GgpError::BadTime { index: 1 })
        ));
        let bad = GgpParams {
            lambda_pose: 0.0,
            ..p
        };
        assert!(Ggp::new(vec![[0.0, 0.0]], vec![0.0], bad).is_err());
        assert!(Ggp::new(vec![[f64::NAN, 0.0]], vec![0.0], p).is_err());
    }
}
