//! A static k-d tree over D-dimensional points for the GGP's pose-only query: the node of
//! least kernel cost, with exactly the brute-force scan's answer (ties go to the lowest index).

use super::kernel::Kernel;

/// Points per leaf: a small linear scan beats deeper recursion.
const LEAF_SIZE: usize = 8;

#[derive(Debug, Clone)]
enum KdNode {
    Leaf {
        start: u32,
        end: u32,
    },
    Split {
        axis: u8,
        value: f64,
        left: u32,
        right: u32,
    },
}

/// The tree: points reordered into leaf order, with their original indices.
#[derive(Debug, Clone)]
pub struct KdTree<const D: usize> {
    nodes: Vec<KdNode>,
    points: Vec<[f64; D]>,
    index: Vec<u32>,
}

/// Squared Euclidean distance, summed in axis order (the brute-force scan uses the same
/// function, so both compare bit-identical costs).
#[inline]
pub fn dist2<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = 0.0;
    for k in 0..D {
        let d = a[k] - b[k];
        s += d * d;
    }
    s
}

impl<const D: usize> KdTree<D> {
    /// A tree over a copy of `points`; queries answer with indices into `points`.
    pub fn new(points: &[[f64; D]]) -> KdTree<D> {
        let mut index: Vec<u32> = (0..points.len() as u32).collect();
        let mut tree = KdTree {
            nodes: Vec::new(),
            points: Vec::with_capacity(points.len()),
            index: Vec::with_capacity(points.len()),
        };
        if !points.is_empty() {
            tree.build(points, &mut index);
        }
        tree
    }

    /// Builds the subtree over `idx` and returns its node id.
    fn build(&mut self, all: &[[f64; D]], idx: &mut [u32]) -> u32 {
        let id = self.nodes.len() as u32;
        if idx.len() <= LEAF_SIZE {
            let start = self.points.len() as u32;
            for &i in idx.iter() {
                self.points.push(all[i as usize]);
                self.index.push(i);
            }
            self.nodes.push(KdNode::Leaf {
                start,
                end: self.points.len() as u32,
            });
            return id;
        }
        // Split on the axis of largest spread, at the median.
        let axis = (0..D)
            .max_by(|&a, &b| {
                let spread = |k: usize| {
                    let (lo, hi) = idx
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &i| {
                            (l.min(all[i as usize][k]), h.max(all[i as usize][k]))
                        });
                    hi - lo
                };
                spread(a).total_cmp(&spread(b))
            })
            .unwrap_or(0);
        let mid = idx.len() / 2;
        idx.select_nth_unstable_by(mid, |&a, &b| {
            all[a as usize][axis].total_cmp(&all[b as usize][axis])
        });
        let value = all[idx[mid] as usize][axis];
        self.nodes.push(KdNode::Leaf { start: 0, end: 0 }); // placeholder, set below
        let (lo, hi) = idx.split_at_mut(mid);
        let left = self.build(all, lo);
        let right = self.build(all, hi);
        self.nodes[id as usize] = KdNode::Split {
            axis: axis as u8,
            value,
            left,
            right,
        };
        id
    }

    /// The point of least `kernel.cost_sq(d², λ)` to `x` among those whose original index is
    /// outside `lo..hi`, as (original index, cost); ties go to the lowest index.
    pub fn nearest_outside(
        &self,
        x: &[f64; D],
        kernel: Kernel,
        lambda: f64,
        lo: usize,
        hi: usize,
    ) -> Option<(usize, f64)> {
        self.least(x, &|d2| kernel.cost_sq(d2, lambda), &|i| i < lo || i >= hi)
    }

    /// The nearest point to `x` as (original index, squared distance).
    pub fn nearest_dist2(&self, x: &[f64; D]) -> Option<(usize, f64)> {
        self.least(x, &|d2| d2, &|_| true)
    }

    /// The point of least `cost(d²)` for a cost non-decreasing in d².
    fn least(
        &self,
        x: &[f64; D],
        cost: &impl Fn(f64) -> f64,
        keep: &impl Fn(usize) -> bool,
    ) -> Option<(usize, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = (u32::MAX, f64::INFINITY);
        self.search(0, x, cost, keep, &mut best);
        (best.0 != u32::MAX).then_some((best.0 as usize, best.1))
    }

    fn search(
        &self,
        node: u32,
        x: &[f64; D],
        cost_of: &impl Fn(f64) -> f64,
        keep: &impl Fn(usize) -> bool,
        best: &mut (u32, f64),
    ) {
        match self.nodes[node as usize] {
            KdNode::Leaf { start, end } => {
                for p in start..end {
                    let i = self.index[p as usize];
                    if !keep(i as usize) {
                        continue;
                    }
                    let cost = cost_of(dist2(x, &self.points[p as usize]));
                    if cost < best.1 || (cost == best.1 && i < best.0) {
                        *best = (i, cost);
                    }
                }
            }
            KdNode::Split {
                axis,
                value,
                left,
                right,
            } => {
                let delta = x[axis as usize] - value;
                let (near, far) = if delta < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                self.search(near, x, cost_of, keep, best);
                // Any point beyond the plane is at least |delta| away; costs are monotone in
                // the distance, so the far side can only tie or win if this bound does.
                if cost_of(delta * delta) <= best.1 {
                    self.search(far, x, cost_of, keep, best);
                }
            }
        }
    }
}
