//! The GGP's fast queries against the brute-force scan, over random demonstrations and
//! queries (a property test with a fixed-seed generator), and the GP baseline.

mod common;

use common::SplitMix;
use simple_bimanual::policy::{Ggp, GgpParams, Kernel, StateKind};

/// A random walk of `n` samples in D dimensions with random (non-decreasing) timestamps,
/// including repeated times and repeated positions (ties) now and then.
fn random_demo<const D: usize>(rng: &mut SplitMix, n: usize) -> (Vec<[f64; D]>, Vec<f64>) {
    let mut p = [0.0; D];
    let mut t = 0.0;
    let mut points = Vec::with_capacity(n);
    let mut times = Vec::with_capacity(n);
    for i in 0..n {
        let r = rng.uniform(0.0, 1.0);
        if i > 0 && r < 0.05 {
            // A repeated sample: the same position at the same time.
        } else if i > 0 && r < 0.1 {
            // A pause: same time step, new position.
            for v in p.iter_mut() {
                *v += rng.uniform(-0.02, 0.02);
            }
        } else {
            for v in p.iter_mut() {
                *v += rng.uniform(-0.03, 0.03);
            }
            t += rng.uniform(0.0, 0.06);
        }
        points.push(p);
        times.push(t);
    }
    (points, times)
}

fn check<const D: usize>(seed: u64, cases: usize) {
    let mut rng = SplitMix(seed);
    for case in 0..cases {
        let n = 1 + (rng.next_u64() % 400) as usize;
        let (points, times) = random_demo::<D>(&mut rng, n);
        let state = [StateKind::Pose, StateKind::Time, StateKind::PoseTime][case % 3];
        let kernel = if case % 2 == 0 {
            Kernel::NegExp
        } else {
            Kernel::SqExp
        };
        let params = GgpParams {
            state,
            kernel_pose: kernel,
            kernel_time: if case % 4 < 2 {
                Kernel::NegExp
            } else {
                Kernel::SqExp
            },
            lambda_pose: rng.uniform(0.01, 0.2),
            lambda_time: rng.uniform(0.01, 0.2),
            // Half the cases with the capped time cost, half with the plain product kernel.
            time_cost_cap: if case % 6 < 3 {
                Some(rng.uniform(0.3, 3.0))
            } else {
                None
            },
            // Look-ahead 1 (the paper) in most cases, 3 (the authors') in some.
            lookahead: if case % 5 == 0 { 3 } else { 1 },
            ..GgpParams::default()
        };
        let ggp = Ggp::new(points.clone(), times.clone(), params).unwrap();
        let t_end = *times.last().unwrap();
        for q in 0..50 {
            // Queries near the data, far from it, exactly on nodes, and at node times.
            let mut x = [0.0; D];
            let k = (rng.next_u64() as usize) % n;
            for (d, v) in x.iter_mut().enumerate() {
                *v = match q % 4 {
                    0 => points[k][d],
                    1 => points[k][d] + rng.uniform(-0.05, 0.05),
                    2 => rng.uniform(-2.0, 2.0),
                    _ => points[k][d] + rng.uniform(-0.5, 0.5),
                };
            }
            let t_b = match q % 3 {
                0 => times[k],
                1 => rng.uniform(-0.2, t_end + 0.2),
                _ => times[(k + 1).min(n - 1)],
            };
            let fast = ggp.query(&x, t_b);
            let slow = ggp.query_brute(&x, t_b);
            assert_eq!(
                fast, slow,
                "case {case} query {q}: {state:?} {kernel:?} n = {n}, x = {x:?}, t_b = {t_b}"
            );
        }
    }
}

#[test]
fn fast_queries_equal_brute_force_in_2d() {
    check::<2>(1, 600);
}

#[test]
fn fast_queries_equal_brute_force_in_3d() {
    check::<3>(2, 600);
}

#[test]
fn pose_time_disambiguates_a_crossing_that_pose_only_cannot() {
    // A square-ish path that passes through the origin twice: first going right along y = 0,
    // then, after going round, going up along x = 0. Samples 0.05 apart at 30 Hz.
    let mut points = Vec::new();
    let mut push_line = |from: [f64; 2], to: [f64; 2], n: usize| {
        for k in 1..=n {
            let u = k as f64 / n as f64;
            points.push([
                from[0] + u * (to[0] - from[0]),
                from[1] + u * (to[1] - from[1]),
            ]);
        }
    };
    push_line([-0.55, 0.0], [0.5, 0.0], 21);
    push_line([0.5, 0.0], [0.5, -0.5], 10);
    push_line([0.5, -0.5], [0.0, -0.5], 10);
    push_line([0.0, -0.5], [0.0, 0.5], 20);
    let at_origin: Vec<usize> = (0..points.len())
        .filter(|&i| points[i][0].abs() < 1e-9 && points[i][1].abs() < 1e-9)
        .collect();
    assert_eq!(at_origin.len(), 2, "the path crosses itself at the origin");
    let (first, second) = (at_origin[0], at_origin[1]);
    let times: Vec<f64> = (0..points.len()).map(|i| i as f64 / 30.0).collect();
    let pose_params = GgpParams {
        state: StateKind::Pose,
        ..GgpParams::default()
    };
    let pose = Ggp::new(points.clone(), times.clone(), pose_params).unwrap();
    let pose_time = Ggp::new(points.clone(), times.clone(), GgpParams::default()).unwrap();
    let x = [0.0, 0.001];
    // Pose only cannot tell the passes apart: the first (lower index) wins either way, and its
    // goal heads right even when the arm is on its second pass, heading up.
    assert_eq!(pose.query(&x, times[second]).node, first);
    // With the time belief each pass selects itself, and the goal follows the right stroke.
    let s = pose_time.query(&x, times[second]);
    assert_eq!(s.node, second);
    assert!(pose_time.label_point(&s)[1] > 0.0, "heading up");
    let s = pose_time.query(&x, times[first]);
    assert_eq!(s.node, first);
    assert!(pose_time.label_point(&s)[0] > 0.0, "heading right");
}
