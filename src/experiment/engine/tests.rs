//! The engine against fake studies: a failed unit, `--resume`, a rerun, shards and merge;
//! units of two studies that share their simulation.

use std::path::{Path, PathBuf};

use super::super::study::{BoundStudy, Plan, StudyError, StudySummary};
use super::reproduce::finish_reproduce;
use super::*;
use crate::io::write_atomic;
use crate::mujoco::{MjError, Warning};

/// Three units; the one named in `diverges` fails as an unstable simulation would. With
/// `shares`, its units' simulations are keyed (`sim K`) and counted in `runs`; its fragment
/// is the shared run's text with its own `tag` (a digit: fragments are JSON) before it.
struct Fake {
    units: Vec<String>,
    diverges: Option<usize>,
    shares: Option<Shares>,
}

/// How a [`Fake`] shares its units.
struct Shares {
    tag: &'static str,
    runs: &'static std::sync::atomic::AtomicUsize,
}

impl Fake {
    fn simulate(&self, index: usize) -> Result<Vec<u8>, StudyError> {
        if let Some(s) = &self.shares {
            s.runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        if self.diverges == Some(index) {
            return Err(StudyError::Engine(MjError::Unstable {
                time: 1.5,
                warning: Warning::BadQacc,
                index: 3,
            }));
        }
        Ok(format!("{index}").into_bytes())
    }
}

impl BoundStudy for Fake {
    fn name(&self) -> &'static str {
        "fake"
    }
    fn config_json(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    fn units(&self) -> &[String] {
        &self.units
    }
    fn unit_cost(&self) -> u32 {
        1
    }
    fn run_unit(&self, index: usize) -> Result<Vec<u8>, StudyError> {
        let shared = self.simulate(index)?;
        self.shared_fragment(index, &shared)
    }
    fn finish(&self, fragments: Vec<Vec<u8>>, dir: &Path) -> Result<StudySummary, StudyError> {
        write_atomic(&dir.join("all.txt"), &fragments.concat())?;
        Ok(StudySummary::default())
    }
    fn runs(&self, _: &[Vec<u8>]) -> Result<Vec<super::super::RunRow>, StudyError> {
        Ok(Vec::new())
    }
    fn headline(&self) -> &'static [&'static str] {
        &[]
    }
    fn shared_key(&self, index: usize) -> Option<String> {
        self.shares.as_ref().map(|_| format!("sim {index}"))
    }
    fn run_shared(&self, index: usize) -> Result<Vec<u8>, StudyError> {
        self.simulate(index)
    }
    fn shared_fragment(&self, _index: usize, shared: &[u8]) -> Result<Vec<u8>, StudyError> {
        let tag = self.shares.as_ref().map_or("", |s| s.tag);
        Ok([tag.as_bytes(), shared].concat())
    }
}

fn batch(diverges: Option<usize>) -> Batch<'static> {
    let jobs = ["a", "b"]
        .iter()
        .map(|label| Job {
            label: label.to_string(),
            bound: Box::new(Fake {
                units: (0..3).map(|k| format!("u{k}")).collect(),
                // Only job b has the failing unit.
                diverges: if *label == "b" { diverges } else { None },
                shares: None,
            }),
        })
        .collect();
    Batch {
        plan: serde_json::json!({"kind": "test"}),
        jobs,
    }
}

#[test]
fn a_failed_unit_leaves_its_study_marked_incomplete_and_resume_reruns_only_it() {
    let out = std::env::temp_dir().join(format!("simple-engine-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let plan = Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 10.0,
    };
    let b = batch(Some(1));
    let r = run_batch(&out, &b, 2, false, None, true).unwrap();
    assert_eq!((r.ran, r.failed.len()), (6, 1));
    assert!(diverged(&r.failed[0].error));
    let finished = finish_reproduce(&out, &plan, &b).unwrap();
    assert_eq!(finished, ["a", "b (incomplete: 1 of 3 units failed)"]);
    assert_eq!(
        std::fs::read_to_string(out.join("a/all.txt")).unwrap(),
        "012"
    );
    assert!(!out.join("b/all.txt").exists());
    let missing = std::fs::read_to_string(out.join("b/missing_units.csv")).unwrap();
    assert!(
        missing.starts_with(
            "unit,kind,error\nu1,diverged,\"simulation became unstable at t = 1.500 s"
        ),
        "{missing}"
    );
    let failures = std::fs::read_to_string(out.join("failures.csv")).unwrap();
    assert_eq!(failures.lines().count(), 2, "{failures}");
    assert!(failures.contains("\nb,u1,diverged,"), "{failures}");
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("| b | **incomplete**: 1 of 3 units failed (u1)"),
        "{readme}"
    );

    // The unit succeeds when rerun: only it runs, the study is written, failures.csv goes.
    let fixed = batch(None);
    let r = run_batch(&out, &fixed, 2, true, None, true).unwrap();
    assert_eq!((r.ran, r.skipped, r.failed.len()), (1, 5, 0));
    finish_reproduce(&out, &plan, &fixed).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("b/all.txt")).unwrap(),
        "012"
    );
    assert!(!out.join("b/missing_units.csv").exists());
    assert!(!out.join("failures.csv").exists());

    // Rerun without --resume, the unit failing again: its old fragment does not stand in.
    let r = run_batch(&out, &b, 2, false, None, true).unwrap();
    assert_eq!(r.failed.len(), 1);
    let finished = finish_reproduce(&out, &plan, &b).unwrap();
    assert_eq!(finished[1], "b (incomplete: 1 of 3 units failed)");
    assert!(out.join("failures.csv").is_file());

    // Shards: the failure recorded in its shard is merged as a failure, not as a unit
    // that no folder has.
    let shards: Vec<PathBuf> = (0..2).map(|k| out.join(format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        let shard = Some(Shard { index: k, count: 2 });
        run_batch(d, &b, 1, false, shard, true).unwrap();
    }
    let merged = out.join("merged");
    gather(&shards, &merged, &b).unwrap();
    let failures = std::fs::read_to_string(merged.join("failures.csv")).unwrap();
    assert!(failures.contains("\nb,u1,diverged,"), "{failures}");
    let finished = finish_reproduce(&merged, &plan, &b).unwrap();
    assert_eq!(finished, ["a", "b (incomplete: 1 of 3 units failed)"]);
    let _ = std::fs::remove_dir_all(&out);
}

/// Two studies whose units simulate the same things, beside one whose units do not share: the
/// shared simulations run once each, in one shard, and each study gets its own fragments (the
/// same bytes as running its units alone); a failed shared run fails the units of both.
#[test]
fn units_that_share_a_simulation_run_it_once_and_each_keeps_its_own_fragment() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let out = std::env::temp_dir().join(format!("simple-engine-shared-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let plan = Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 10.0,
    };
    let sharing = |diverges: Option<usize>| Batch {
        plan: serde_json::json!({"kind": "test-shared"}),
        jobs: [("a", Some("1")), ("x", None), ("b", Some("2"))]
            .into_iter()
            .map(|(label, tag)| Job {
                label: label.to_owned(),
                bound: Box::new(Fake {
                    units: (0..3).map(|k| format!("u{k}")).collect(),
                    diverges,
                    shares: tag.map(|tag| Shares { tag, runs: &RUNS }),
                }),
            })
            .collect(),
    };
    let b = sharing(None);
    let r = run_batch(&out, &b, 2, false, None, true).unwrap();
    assert_eq!((r.ran, r.failed.len()), (9, 0));
    // Three simulations for the six units of a and b (x's units are their own, uncounted).
    assert_eq!(RUNS.swap(0, Ordering::Relaxed), 3);
    let finished = finish_reproduce(&out, &plan, &b).unwrap();
    assert_eq!(finished, ["a", "x", "b"]);
    let read = |dir: &Path, study: &str| std::fs::read_to_string(dir.join(study).join("all.txt"));
    assert_eq!(read(&out, "a").unwrap(), "101112");
    assert_eq!(read(&out, "b").unwrap(), "202122");
    assert_eq!(read(&out, "x").unwrap(), "012");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(log.contains("b u1 0.000 s ("), "{log}");
    assert!(log.contains(" (the run of a/u1)\n"), "{log}");

    // Shards: a shared unit goes with the one whose run it takes, so that the four shards
    // still simulate each thing once, and their merge is the whole run.
    let shards: Vec<PathBuf> = (0..4).map(|k| out.join(format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        let shard = Some(Shard { index: k, count: 4 });
        run_batch(d, &b, 1, false, shard, true).unwrap();
    }
    assert_eq!(RUNS.swap(0, Ordering::Relaxed), 3);
    let merged = out.join("merged");
    gather(&shards, &merged, &b).unwrap();
    finish_reproduce(&merged, &plan, &b).unwrap();
    for study in ["a", "b", "x"] {
        assert_eq!(read(&merged, study).unwrap(), read(&out, study).unwrap());
    }

    // --resume with one of a pair's fragments gone: that unit runs alone, its own way.
    std::fs::remove_file(out.join(".units/b/u2.json")).unwrap();
    let r = run_batch(&out, &b, 2, true, None, true).unwrap();
    assert_eq!((r.ran, r.skipped), (1, 8));
    assert_eq!(RUNS.swap(0, Ordering::Relaxed), 1);
    finish_reproduce(&out, &plan, &b).unwrap();
    assert_eq!(read(&out, "b").unwrap(), "202122");

    // A shared run that fails fails both units that take it, as diverged.
    let failing = sharing(Some(1));
    let r = run_batch(&out, &failing, 2, false, None, true).unwrap();
    let mut failed: Vec<_> = r
        .failed
        .iter()
        .map(|f| (f.study.as_str(), f.unit.as_str()))
        .collect();
    failed.sort();
    assert_eq!(failed, [("a", "u1"), ("b", "u1"), ("x", "u1")]);
    assert!(r.failed.iter().all(|f| diverged(&f.error)));
    let _ = std::fs::remove_dir_all(&out);
}
