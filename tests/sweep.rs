//! `simple sweep`: the same bytes for any --jobs and for shards merged, a resumed sweep ends
//! as an uninterrupted one, its statistics follow from its rows, and a bad spec exits 2 and
//! writes nothing.

mod common;

use common::{scratch, simple};

use std::path::{Path, PathBuf};
use std::process::Output;

/// A small sweep: two policies × two time length scales, zipped with two perturbations,
/// two seeds, 30 rollouts each.
const SPEC: &str = r#"
study = "rollouts"
seeds = [0, 1]
[base]
rollouts = 30
steps = 240
[grid]
"variants" = [["pose_time"], ["time_only"]]
"policy.lambda_time_s" = [0.05, 0.2]
[zip]
"perturbation.kind" = ["none", "hold"]
"noise_std" = [0.01, 0.005]
"#;

fn spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    simple()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every output file (fragments and run.log excluded).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if e.path().is_file() && name != "run.log" {
            out.push((name, std::fs::read(e.path()).unwrap()));
        }
    }
    out.sort();
    out
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (outputs(a), outputs(b));
    assert_eq!(
        x.iter().map(|f| &f.0).collect::<Vec<_>>(),
        y.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(x.len() >= 8, "only {} files", x.len());
    for (p, q) in x.iter().zip(&y) {
        assert!(p.1 == q.1, "{} differs", p.0);
    }
}

#[test]
fn jobs_shards_and_resume_give_the_same_bytes() {
    let dir = scratch("bytes");
    let s = spec(&dir, "small.toml", SPEC);
    let (one, two) = (dir.join("j1"), dir.join("j2"));
    ok(&sweep(&s, &one, &["--jobs", "1"]));
    ok(&sweep(&s, &two, &["--jobs", "2"]));
    assert_same(&one, &two);
    // Shards, merged.
    let (a, b, merged) = (dir.join("s0"), dir.join("s1"), dir.join("merged"));
    ok(&sweep(&s, &a, &["--shard", "0/2"]));
    ok(&sweep(&s, &b, &["--shard", "1/2"]));
    assert!(
        !a.join("runs.csv").exists(),
        "one shard alone finished the sweep"
    );
    ok(&simple()
        .arg("merge")
        .arg(&a)
        .arg(&b)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap());
    assert_same(&one, &merged);
    // Some fragments lost (a killed run), then --resume: the same bytes.
    let units = two.join(".units/v001-s0");
    let lost: Vec<PathBuf> = std::fs::read_dir(&units)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(!lost.is_empty());
    for p in &lost {
        std::fs::remove_file(p).unwrap();
    }
    std::fs::remove_file(two.join("runs.csv")).unwrap();
    let o = sweep(&s, &two, &["--resume"]);
    ok(&o);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains(&format!("ran {} units", lost.len())),
        "{said}"
    );
    assert_same(&one, &two);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_tables_hold_every_row_and_statistics_that_follow_from_them() {
    let dir = scratch("stats");
    let s = spec(&dir, "small.toml", SPEC);
    let out = dir.join("out");
    ok(&sweep(&s, &out, &[]));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = runs.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // A column per swept key, named by its key path; the metrics carry their units.
    for col in [
        "variant",
        "variants",
        "policy.lambda_time_s",
        "perturbation.kind",
        "noise_std",
        "seed",
        "final_err",
        "converged",
        "hold_belief_advance_s",
    ] {
        assert!(header.contains(&col), "no column {col} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 2 × 2 × 2 variants × 2 seeds × 30 rollouts.
    assert_eq!(rows.len(), 8 * 2 * 30);
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    // The mean and the Wilson interval of v001 (pose_time, λ_t 0.05, held) from the rows.
    let v1: Vec<&Vec<&str>> = rows
        .iter()
        .filter(|r| r[col("variant")] == "v001")
        .collect();
    assert_eq!(v1.len(), 60);
    assert!(v1.iter().all(|r| r[col("perturbation.kind")] == "hold"));
    let fe: Vec<f64> = v1
        .iter()
        .map(|r| r[col("final_err")].parse().unwrap())
        .collect();
    let mean = fe.iter().sum::<f64>() / fe.len() as f64;
    let k = v1.iter().filter(|r| r[col("converged")] == "true").count();
    let variants = std::fs::read_to_string(out.join("variants.csv")).unwrap();
    let vh: Vec<&str> = variants.lines().next().unwrap().split(',').collect();
    let vcol = |n: &str| vh.iter().position(|h| *h == n).unwrap();
    let find = |metric: &str| -> Vec<String> {
        variants
            .lines()
            .map(|l| l.split(',').map(str::to_owned).collect::<Vec<_>>())
            .find(|r| r[0] == "v001" && r[vcol("metric")] == metric)
            .unwrap()
    };
    // Both tables hold 6 decimals (a number without a unit): each cell within 5e-7 of its
    // value, so the mean of the rounded rows is within 5e-7 of the mean, and the rounded mean,
    // interval ends and rate within another 5e-7.
    let tol = 1.0e-6 + 1e-12;
    let m = find("final_err");
    assert_eq!(m[vcol("n")], "60");
    assert!((m[vcol("mean")].parse::<f64>().unwrap() - mean).abs() < tol);
    assert_eq!(m[vcol("ci_method")], "t");
    let (lo, hi): (f64, f64) = (
        m[vcol("ci95_low")].parse().unwrap(),
        m[vcol("ci95_high")].parse().unwrap(),
    );
    assert!(lo < mean && mean < hi && (hi + lo - 2.0 * mean).abs() < 3.0 * tol);
    let c = find("converged");
    assert_eq!(c[vcol("kind")], "rate");
    assert!((c[vcol("mean")].parse::<f64>().unwrap() - k as f64 / 60.0).abs() <= 5e-7);
    assert_eq!(c[vcol("ci_method")], "wilson");
    // The time belief of a held pose + time policy virtually stops (a 1 s hold moves it by a
    // fraction of that), a time-only one runs on for the whole second.
    let held = |v: &str| -> f64 {
        let r: Vec<f64> = rows
            .iter()
            .filter(|r| r[col("variant")] == v)
            .map(|r| r[col("hold_belief_advance_s")].parse().unwrap())
            .collect();
        r.iter().sum::<f64>() / r.len() as f64
    };
    let (pose_time, time_only) = (held("v001"), held("v005"));
    assert!(
        pose_time < 0.2,
        "pose_time's belief moved {pose_time} s in a 1 s hold"
    );
    assert!(
        (time_only - 1.0).abs() < 0.05,
        "time_only's moved {time_only} s"
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["about"]["runs"].as_array().unwrap().len(), 16);
    assert_eq!(manifest["config"]["study"], "rollouts");
    for f in ["final_err.png", "converged.svg", "README.md"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A sweep of two grid axes draws a heat map per rate (issue 32's operating-range maps): each
/// cell's caption is its successes over its runs, pooled over the seeds (and here the rollouts'
/// policy variants), as runs.csv counts them.
#[test]
fn a_two_axis_sweep_maps_each_rate_with_the_counts_of_its_rows() {
    let dir = scratch("map");
    let s = spec(
        &dir,
        "map.toml",
        r#"
study = "rollouts"
seeds = [0, 1]
[base]
rollouts = 12
steps = 240
"perturbation.kind" = "hold"
[grid]
"policy.lambda_time_s" = [0.05, 0.2]
"noise_std" = [0.005, 0.05]
"#,
    );
    let out = dir.join("out");
    ok(&sweep(&s, &out, &[]));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = runs.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let svg = std::fs::read_to_string(out.join("converged_map.svg")).unwrap();
    let mut captions = 0;
    for lt in ["0.05", "0.2"] {
        for ns in ["0.005", "0.05"] {
            let cell: Vec<&Vec<&str>> = rows
                .iter()
                .filter(|r| r[col("policy.lambda_time_s")] == lt && r[col("noise_std")] == ns)
                .collect();
            let k = cell
                .iter()
                .filter(|r| r[col("converged")] == "true")
                .count();
            // 12 rollouts × 2 seeds × the study's 3 policy variants per cell.
            assert_eq!(cell.len(), 72);
            let caption = format!("\n{k}/72\n");
            assert!(svg.contains(&caption), "no caption {caption} in the map");
            captions += 1;
        }
    }
    assert_eq!(captions, 4);
    assert!(out.join("converged_map.png").is_file());
    // The line figures stay beside the map.
    assert!(out.join("converged.svg").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_specs_exit_2_and_write_nothing() {
    let dir = scratch("bad");
    let cases = [
        (
            "unknown_key",
            "study = \"rollouts\"\nseeds = [0]\n[grid]\n\"rolouts\" = [1, 2]\n",
            "rollouts",
        ),
        (
            "empty_axis",
            "study = \"rollouts\"\nseeds = [0]\n[grid]\n\"rollouts\" = []\n",
            "no values",
        ),
        (
            "wrong_type",
            "study = \"rollouts\"\nseeds = [0]\n[grid]\n\"rollouts\" = [\"many\"]\n",
            "an integer",
        ),
        (
            "zip",
            "study = \"rollouts\"\nseeds = [0]\n[zip]\n\"rollouts\" = [1, 2]\n\"steps\" = [3]\n",
            "one length",
        ),
        ("spec_field", "study = \"rollouts\"\nsead = [0]\n", "sead"),
        ("study", "study = \"rolls\"\nseeds = [0]\n", "unknown study"),
        (
            "seeds",
            "study = \"rollouts\"\nseeds = []\n",
            "at least one seed",
        ),
    ];
    for (name, text, needle) in cases {
        let s = spec(&dir, &format!("{name}.toml"), text);
        let out = dir.join(format!("out-{name}"));
        let o = sweep(&s, &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
    // A sweep does not write over another sweep's folder without --resume.
    let first = spec(
        &dir,
        "first.toml",
        "study = \"rollouts\"\nseeds = [0]\n[base]\nrollouts = 5\n",
    );
    let other = spec(
        &dir,
        "other.toml",
        "study = \"rollouts\"\nseeds = [1]\n[base]\nrollouts = 5\n",
    );
    let out = dir.join("shared");
    ok(&sweep(&first, &out, &[]));
    let before = outputs(&out);
    let o = sweep(&other, &out, &[]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("another batch"));
    let after = outputs(&out);
    assert!(before == after, "the other sweep changed the folder");
    std::fs::remove_dir_all(&dir).unwrap();
}
