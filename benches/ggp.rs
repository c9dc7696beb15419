//! GGP benchmarks: the paper's 200 × 200 rollout ablation per variant (a plain numpy version
//! takes about 0.8 s per variant on this class of machine), and the query time against the
//! demonstration length n = 10² … 10⁵, fast path beside the brute-force scan.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use simple_bimanual::experiment::rollouts::{rollout, variant_ggp, RolloutParams, Variant};
use simple_bimanual::policy::{letters, Ggp, GgpParams, StateKind};
use simple_bimanual::rng::Rng;

fn ablation(c: &mut Criterion) {
    let demo = letters::letter_b();
    let params = RolloutParams::default();
    let mut group = c.benchmark_group("ablation_200x200");
    group.sample_size(20);
    for variant in [Variant::PoseTime, Variant::PoseOnly] {
        let ggp = variant_ggp(&demo, variant, &params).unwrap();
        group.bench_function(variant.name(), |b| {
            b.iter(|| {
                // One thread: 200 rollouts of 200 steps.
                for r in 0..params.rollouts {
                    let mut rng = Rng::for_unit(params.seed, variant.name(), r as u64);
                    black_box(rollout(&ggp, &demo, &params, &mut rng));
                }
            })
        });
    }
    group.finish();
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

fn queries(c: &mut Criterion) {
    let mut group = c.benchmark_group("query_vs_n");
    group.sample_size(30);
    group.measurement_time(std::time::Duration::from_secs(2));
    group.warm_up_time(std::time::Duration::from_millis(500));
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
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    let (x, t) = &qs[i % qs.len()];
                    i += 1;
                    black_box(ggp.query(x, *t))
                })
            });
            if state == StateKind::PoseTime {
                let mut j = 0;
                group.bench_with_input(BenchmarkId::new("brute_force", n), &n, |b, _| {
                    b.iter(|| {
                        let (x, t) = &qs[j % qs.len()];
                        j += 1;
                        black_box(ggp.query_brute(x, *t))
                    })
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, ablation, queries);
criterion_main!(benches);
