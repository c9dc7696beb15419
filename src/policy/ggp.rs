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

use super::kdtree::{dist2, KdTree};
use super::kernel::Kernel;

/// What the GGP's state is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StateKind {
    /// Pose only: a reactive "feedback" policy.
    #[serde(rename = "pose_only")]
    Pose,
    /// Time only: a "feed-forward" policy.
    #[serde(rename = "time_only")]
    Time,
    /// Pose and time belief, with the product kernel (SIMPLe's choice).
    #[serde(rename = "pose_time")]
    PoseTime,
}

impl std::str::FromStr for StateKind {
    type Err = super::kernel::UnknownChoice;
    fn from_str(s: &str) -> Result<StateKind, Self::Err> {
        match s {
            "pose" | "pose_only" => Ok(StateKind::Pose),
            "time" | "time_only" => Ok(StateKind::Time),
            "pose_time" | "pose+time" => Ok(StateKind::PoseTime),
            other => Err(super::kernel::UnknownChoice {
                what: "state",
                name: other.to_owned(),
                expected: "pose_only, time_only or pose_time",
            }),
        }
    }
}

/// How the time belief moves after a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeliefUpdate {
    /// The paper's rule (§III-D): t_b ← the time of the selected goal, however far that is.
    #[default]
    GoalTime,
    /// The authors' code (SIMPLe `panda.py` at bcd86cb, `GGP()`): the time kernel is centred
    /// `lookahead` samples after the belief μ; while σ is below its threshold μ moves by at
    /// most one sample per policy step towards the most correlated node, above it μ jumps
    /// there; the attractor is the node `lookahead` samples after the new μ. A held arm's
    /// belief then advances by at most a sample per step and only as far as pose and time
    /// agree.
    OneSample,
}

impl std::str::FromStr for BeliefUpdate {
    type Err = super::kernel::UnknownChoice;
    fn from_str(s: &str) -> Result<BeliefUpdate, Self::Err> {
        match s {
            "goal_time" => Ok(BeliefUpdate::GoalTime),
            "one_sample" => Ok(BeliefUpdate::OneSample),
            other => Err(super::kernel::UnknownChoice {
                what: "belief update",
                name: other.to_owned(),
                expected: "goal_time or one_sample",
            }),
        }
    }
}

/// GGP hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GgpParams {
    /// What the state is made of: pose + time for SIMPLe (paper §V).
    pub state: StateKind,
    /// Kernel on position: the negative exponential (paper §V).
    pub kernel_pose: Kernel,
    /// Kernel on time: the negative exponential (paper §V).
    pub kernel_time: Kernel,
    /// λ_x, in the demonstration's length unit (m on the robot): 0.05 (paper; authors' code).
    pub lambda_pose: f64,
    /// λ_t, s: 0.05 (paper).
    pub lambda_time: f64,
    /// Cap on the time part of the cost −ln k_t, i.e. a floor e^{−cap} on the time kernel:
    /// a node far from the time belief is penalised by at most this much, so a pose match
    /// can still win there. Without it (`None`, the plain product kernel) the time term
    /// dominates whenever the demonstration moves slower than λ_x / λ_t (1 m/s by default):
    /// the time belief then keeps running ahead of an arm that is held still. The authors'
    /// code clips the time term at 1 (their SIMPLe `ggp.py`); we use 2 (k_t ≥ e⁻²): with 1,
    /// an arm that lags 5 cm behind its goal can already match an earlier pass of the path
    /// and loop (seen in coupled execution of the dual recording); with 3 or more a held arm's
    /// belief runs ahead as without a cap (tests/execution.rs).
    pub time_cost_cap: Option<f64>,
    /// σ_th of eq. 15; None: σ at distance λ for the kernel (1 − e⁻¹ for the negative
    /// exponential, paper §III; the authors' code uses 1 − e⁻²).
    #[serde(default)]
    pub sigma_threshold: Option<f64>,
    /// Goal look-ahead, nodes: the label (the attractor) of node i is node i + this, capped at
    /// the last. 1 is the paper's next sample (§III); the authors' code looks 3 ahead.
    #[serde(default = "default_lookahead")]
    pub lookahead: usize,
    /// How the time belief moves (the paper's jump to the goal's time, or the authors' one
    /// sample per step).
    #[serde(default)]
    pub belief_update: BeliefUpdate,
}

fn default_lookahead() -> usize {
    1
}

impl GgpParams {
    /// The GGP as the authors' code ran the paper's robot experiments (SIMPLe at bcd86cb,
    /// "final experiments done for the last round of review", `panda.py` `GGP()`): the time
    /// term −|i − c|/λ_i clipped at 1, σ_th = 1 − e⁻², the belief moving one sample per step
    /// ([`BeliefUpdate::OneSample`]) and the attractor 3 samples ahead. With the clip at 1 a
    /// node within λ_x of the hand always has k ≥ e⁻², so an arm held on its own path keeps
    /// β = 1 and an attractor that runs ahead of it until the pose term stops the belief:
    /// a steady pull along the path, which the paper's person feels and overcomes. This is
    /// also how the paper's "σ(λ)" reads once the time term is clipped at 1: the uncertainty
    /// when the closest node is at distance λ_x with the time term at its clip,
    /// 1 − e^{−(1 + 1)}.
    pub fn authors_code() -> GgpParams {
        GgpParams {
            time_cost_cap: Some(1.0),
            sigma_threshold: Some(1.0 - (-2f64).exp()),
            lookahead: 3,
            belief_update: BeliefUpdate::OneSample,
            ..GgpParams::default()
        }
    }

    /// The GGP as the paper's text reads (§III, §V): σ_th = σ(λ) = 1 − e⁻¹ (the pose kernel
    /// alone at distance λ_x), the goal the next sample, t_b ← the goal's time. The text
    /// gives no clip of the time term; this keeps the project's cap of 2 (without one a held
    /// arm's belief runs ahead, tests/execution.rs). These are [`GgpParams::default`]'s.
    pub fn paper_text() -> GgpParams {
        GgpParams {
            sigma_threshold: Some(Kernel::NegExp.sigma_threshold()),
            ..GgpParams::default()
        }
    }
}

impl Default for GgpParams {
    fn default() -> GgpParams {
        GgpParams {
            state: StateKind::PoseTime,
            kernel_pose: Kernel::NegExp,
            kernel_time: Kernel::NegExp,
            lambda_pose: 0.05,
            lambda_time: 0.05,
            time_cost_cap: Some(2.0),
            sigma_threshold: None,
            lookahead: 1,
            belief_update: BeliefUpdate::GoalTime,
        }
    }
}

/// Why a GGP could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GgpError {
    /// No positions were given.
    #[error("a GGP needs at least one node")]
    Empty,
    /// Positions and timestamps differ in number.
    #[error("{points} positions but {times} timestamps")]
    SizeMismatch {
        /// Number of positions.
        points: usize,
        /// Number of timestamps.
        times: usize,
    },
    /// A timestamp is NaN or infinite, or earlier than the one before it.
    #[error("timestamps must be finite and non-decreasing (sample {index})")]
    BadTime {
        /// The offending sample.
        index: usize,
    },
    /// A position has a NaN or infinite coordinate.
    #[error("position {index} is not finite")]
    BadPosition {
        /// The offending sample.
        index: usize,
    },
    /// A length scale is zero, negative or not finite.
    #[error(
        "length scales must be positive and finite (λ_x = {lambda_pose}, λ_t = {lambda_time})"
    )]
    BadLengthScale {
        /// λ_x as given.
        lambda_pose: f64,
        /// λ_t as given, s.
        lambda_time: f64,
    },
}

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

    fn selection(&self, node: usize, cost: f64) -> Selection {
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
    fn pose_cost(&self, x: &[f64; D], i: usize) -> f64 {
        self.params
            .kernel_pose
            .cost_sq(dist2(x, &self.points[i]), self.params.lambda_pose)
    }

    /// The uncapped time cost (monotone in |t_i − t_b|).
    #[inline]
    fn raw_time_cost(&self, t_b: f64, i: usize) -> f64 {
        self.params
            .kernel_time
            .cost((self.times[i] - t_b).abs(), self.params.lambda_time)
    }

    #[inline]
    fn cap(&self) -> f64 {
        self.params.time_cost_cap.unwrap_or(f64::INFINITY)
    }

    #[inline]
    fn time_cost(&self, t_b: f64, i: usize) -> f64 {
        self.raw_time_cost(t_b, i).min(self.cap())
    }

    /// The canonical cost of node i: the quantity both query paths minimise.
    #[inline]
    fn cost(&self, x: &[f64; D], t_b: f64, i: usize) -> f64 {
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
    fn scan_from_time(&self, x: &[f64; D], t_b: f64) -> Selection {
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

    /// The node whose time is nearest to `t` (the earlier on a tie).
    fn nearest_index(&self, t: f64) -> usize {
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
