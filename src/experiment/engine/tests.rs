//! The engine against a fake study: a failed unit, `--resume`, a rerun, shards and merge.

use std::path::{Path, PathBuf};

use super::super::study::{BoundStudy, Plan, StudyError, StudySummary};
use super::reproduce::finish_reproduce;
use super::*;
use crate::io::write_atomic;
    use crate::mujoco::{MjError, Warning};

    /// Three units; the one named in `diverges` fails as an unstable simulation would.
    struct Fake {
        units: Vec<String>,
        diverges: Option<usize>,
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
            if self.diverges == Some(index) {
                return Err(StudyError::Engine(MjError::Unstable {
                    time: 1.5,
                    warning: Warning::BadQacc,
                    index: 3,
                }));
            }
            Ok(format!("{index}").into_bytes())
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
