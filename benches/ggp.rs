//! GGP benchmarks: the paper's 200 × 200 rollout ablation per variant (a plain numpy version
//! takes about 0.8 s per variant on this class of machine), and the query time against the
//! demonstration length n = 10² … 10⁵, fast path beside the brute-force scan.

mod common;

use std::hint::black_box;
use std::time::Duration;

use common::{Harness, Settings};
use simple_bimanual::experiment::rollouts::{rollout, variant_ggp, RolloutParams, Variant};
use simple_bimanual::policy::{letters, Ggp, GgpParams, StateKind};
use simple_bimanual::rng::Rng;

fn ablation() {
    let demo = letters::letter_b();
    let params = RolloutParams::default();
    let mut h = Harness::new("ablation_200x200");
    for variant in [Variant::PoseTime, Variant::PoseOnly] {
        let ggp = variant_ggp(&demo, variant, &params).unwrap();
        h.iter(variant.name(), Settings::default().samples(20), || {
            // One thread: 200 rollouts of 200 steps.
            for r in 0..params.rollouts {
                let mut rng = Rng::for_unit(params.seed, variant.name(), r as u64);
                black_box(rollout(&ggp, &demo, &params, &mut rng));
            }
        });
    }
}

/// A 2-D random walk of n samples at 30 Hz, 2.5 cm apart on average.
fn walk(n: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut rng = Rng::for_unit(1, "walk", n as u64);
    let mut p = [0.0, 0.0];
    let mut heading: f64 = 0.0;
    let mut pts = Vec::with_capacity(n);
    for _ in 0..n {
        heading += 0.3 * rng.normal();
        p[0] += 0.025 * heading.cos();
        p[1] += 0.025 * heading.sin();
        pts.push(p);
    }
    (pts, (0..n).map(|i| i as f64 / 30.0).collect())
}

fn queries() {
    let mut h = Harness::new("query_vs_n");
    let settings = Settings::default()
        .measure(Duration::from_secs(2))
        .warm_up(Duration::from_millis(500));
    for n in [100usize, 1_000, 10_000, 100_000] {
        let (pts, times) = walk(n);
        let mut rng = Rng::for_unit(2, "queries", n as u64);
        let qs: Vec<([f64; 2], f64)> = (0..1000)
            .map(|_| {
                let k = (rng.uniform() * n as f64) as usize % n;
                (
                    [
                        pts[k][0] + 0.01 * rng.normal(),
                        pts[k][1] + 0.01 * rng.normal(),
                    ],
                    times[k],
                )
            })
            .collect();
        for state in [StateKind::PoseTime, StateKind::Pose] {
            let ggp = Ggp::new(
                pts.clone(),
                times.clone(),
                GgpParams {
                    state,
                    ..GgpParams::default()
                },
            )
            .unwrap();
            let name = match state {
                StateKind::PoseTime => "pose_time",
                _ => "pose_only",
            };
            let mut i = 0;
            h.iter(&format!("{name}/{n}"), settings, || {
                let (x, t) = &qs[i % qs.len()];
                i += 1;
                ggp.query(x, *t)
            });
            if state == StateKind::PoseTime {
                let mut j = 0;
                h.iter(&format!("brute_force/{n}"), settings, || {
                    let (x, t) = &qs[j % qs.len()];
                    j += 1;
                    ggp.query_brute(x, *t)
                });
            }
        }
    }
}

fn main() {
    ablation();
    queries();
}
