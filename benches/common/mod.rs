//! The benchmarks' own harness: warm-up, then samples of a measured number of iterations each,
//! summarised by the median and quartiles of the time per iteration. It replaces criterion,
//! whose build (about 50 CPU-s, the largest of the dev-dependencies) every `cargo test` paid
//! although no test uses it; the benchmarks print ratios of medians measured in the same run,
//! which is all they took from it.
//!
//! Arguments, as cargo passes them: `cargo bench --bench NAME -- FILTER` measures the
//! benchmarks whose `group/name` contains FILTER (every one without a filter);
//! `cargo test --benches` (no `--bench`) runs each benchmark's body once, as a smoke test.

#![allow(dead_code)] // each bench uses part of it

use std::hint::black_box;
use std::time::{Duration, Instant};

/// How long a benchmark warms up and measures, and in how many samples.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    pub samples: usize,
    pub warm_up: Duration,
    pub measure: Duration,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            samples: 30,
            warm_up: Duration::from_secs(1),
            measure: Duration::from_secs(3),
        }
    }
}

impl Settings {
    pub fn samples(self, samples: usize) -> Settings {
        Settings { samples, ..self }
    }
    pub fn warm_up(self, warm_up: Duration) -> Settings {
        Settings { warm_up, ..self }
    }
    pub fn measure(self, measure: Duration) -> Settings {
        Settings { measure, ..self }
    }
}

/// The time per iteration over the samples, ns.
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    pub median_ns: f64,
    pub q1_ns: f64,
    pub q3_ns: f64,
    pub samples: usize,
    /// Iterations per sample.
    pub iters: u64,
}

/// The quantile `f` ∈ [0, 1] of `v` (nearest rank on the sorted values).
pub fn quantile(v: &[f64], f: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * f).round() as usize]
}

/// `ns` in the unit that suits it.
pub fn time(ns: f64) -> String {
    match ns {
        x if x < 1e3 => format!("{x:.1} ns"),
        x if x < 1e6 => format!("{:.2} µs", x / 1e3),
        x if x < 1e9 => format!("{:.2} ms", x / 1e6),
        x => format!("{:.3} s", x / 1e9),
    }
}

/// One benchmark binary's group of measurements.
pub struct Harness {
    group: String,
    filter: Option<String>,
    measuring: bool,
    results: Vec<(String, Summary)>,
}

impl Harness {
    /// The harness of group `group`, configured from the binary's arguments.
    pub fn new(group: &str) -> Harness {
        let args: Vec<String> = std::env::args().skip(1).collect();
        Harness {
            group: group.to_owned(),
            filter: args.iter().find(|a| !a.starts_with("--")).cloned(),
            measuring: args.iter().any(|a| a == "--bench"),
            results: Vec::new(),
        }
    }

    /// Whether this run measures (`cargo bench`), rather than run each body once.
    pub fn measuring(&self) -> bool {
        self.measuring
    }

    /// Times `name`: `run(n)` performs n iterations and returns the time they took (so that
    /// set-up between them can be left out). Returns the median per iteration in ns, or
    /// `None` when not measured (filtered out, or a smoke run).
    pub fn custom(
        &mut self,
        name: &str,
        settings: Settings,
        mut run: impl FnMut(u64) -> Duration,
    ) -> Option<f64> {
        let full = format!("{}/{name}", self.group);
        if self
            .filter
            .as_ref()
            .is_some_and(|f| !full.contains(f.as_str()))
        {
            return None;
        }
        if !self.measuring {
            run(1);
            return None;
        }
        // Warm-up, doubling the iterations, which also estimates the time of one.
        let (mut n, mut spent, mut done) = (1u64, Duration::ZERO, 0u64);
        while spent < settings.warm_up {
            spent += run(n);
            done += n;
            n = n.saturating_mul(2);
        }
        let per_iter = spent.as_secs_f64() / done as f64;
        let samples = settings.samples.max(1);
        let budget = settings.measure.as_secs_f64() / samples as f64;
        let iters = ((budget / per_iter.max(1e-12)) as u64).max(1);
        let times: Vec<f64> = (0..samples)
            .map(|_| run(iters).as_secs_f64() * 1e9 / iters as f64)
            .collect();
        let s = Summary {
            median_ns: quantile(&times, 0.5),
            q1_ns: quantile(&times, 0.25),
            q3_ns: quantile(&times, 0.75),
            samples,
            iters,
        };
        println!(
            "{full:<40} {:>10} median (quartiles {}–{}), {samples} samples × {iters}",
            time(s.median_ns),
            time(s.q1_ns),
            time(s.q3_ns),
        );
        self.results.push((name.to_owned(), s));
        Some(s.median_ns)
    }

    /// Times one call of `f` per iteration.
    pub fn iter<R>(
        &mut self,
        name: &str,
        settings: Settings,
        mut f: impl FnMut() -> R,
    ) -> Option<f64> {
        self.custom(name, settings, |n| {
            let t0 = Instant::now();
            for _ in 0..n {
                black_box(f());
            }
            t0.elapsed()
        })
    }

    /// The median of `name` (ns), if it was measured in this run.
    pub fn median_ns(&self, name: &str) -> Option<f64> {
        self.results
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s.median_ns)
    }
}
