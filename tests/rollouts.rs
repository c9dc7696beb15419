//! The rollout ablation (paper Fig. 6): with the time belief the GGP converges, without it the
//! junction of the strokes makes it fail; on the built-in B and on letters we did not design.

mod common;

use std::path::{Path, PathBuf};

use simple_bimanual::experiment::rollouts::{run_variant, write_all, RolloutParams, Variant};
use simple_bimanual::policy::{letters, Demonstration};

/// The inequalities the issue asks for, on one demonstration.
fn assert_time_belief_wins(demo: &Demonstration<2>, what: &str) {
    let p = RolloutParams::default();
    let pt = run_variant(demo, Variant::PoseTime, &p, 2)
        .unwrap()
        .summary();
    let po = run_variant(demo, Variant::PoseOnly, &p, 2)
        .unwrap()
        .summary();
    assert!(
        pt.converged_fraction >= 0.99,
        "{what}: pose_time converged {}",
        pt.converged_fraction
    );
    assert!(
        pt.final_err_mean <= po.final_err_mean / 5.0,
        "{what}: mean final error {} (pose_time) vs {} (pose_only)",
        pt.final_err_mean,
        po.final_err_mean
    );
    assert!(
        po.final_err_max >= 10.0 * pt.final_err_max,
        "{what}: max final error {} (pose_only) vs {} (pose_time)",
        po.final_err_max,
        pt.final_err_max
    );
}

#[test]
fn time_belief_resolves_the_junction_of_the_builtin_b() {
    assert_time_belief_wins(&letters::letter_b(), "builtin B");
}

/// Whether a polyline crosses or touches itself: two non-neighbouring segments intersect, or
/// two samples far apart along the stroke come within a quarter of the sample spacing.
fn self_crossing_or_touching(p: &[[f64; 2]]) -> bool {
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let spacing = p
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum::<f64>()
        / (p.len() - 1) as f64;
    for i in 0..p.len() - 1 {
        for j in i + 2..p.len() - 1 {
            let (a, b, c, d) = (p[i], p[i + 1], p[j], p[j + 1]);
            let d1 = cross(c, d, a);
            let d2 = cross(c, d, b);
            let d3 = cross(a, b, c);
            let d4 = cross(a, b, d);
            if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
                return true;
            }
            if j > i + 10 && (a[0] - c[0]).hypot(a[1] - c[1]) < 0.25 * spacing {
                return true;
            }
        }
    }
    false
}

/// A Hershey cursive glyph (Debian's hershey-fonts-data, installed by scripts/setup), written
/// to a CSV file and read back through the same loader as `--demo`.
fn hershey_csv(c: char, dir: &Path) -> Demonstration<2> {
    let font = Path::new(letters::HERSHEY_DIR).join("cursive.jhf");
    assert!(
        font.is_file(),
        "{} is missing: install Debian's hershey-fonts-data (./scripts/setup does)",
        font.display()
    );
    let demo = letters::hershey_letter(&font, c, letters::B_SAMPLES).unwrap();
    let path = dir.join(format!("{c}.csv"));
    demo.write_csv(&path).unwrap();
    Demonstration::<2>::read_csv(&path).unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("simple-rollouts-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn time_belief_wins_on_hand_drawn_letters_we_did_not_design() {
    let dir = temp_dir("hershey");
    for c in ['l', 'b', 'f'] {
        let demo = hershey_csv(c, &dir);
        assert!(
            self_crossing_or_touching(&demo.positions),
            "cursive {c:?} should cross itself"
        );
        assert_time_belief_wins(&demo, &format!("cursive {c:?}"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let base = temp_dir("jobs");
    let demo = letters::letter_b();
    let params = RolloutParams {
        rollouts: 40,
        steps: 200,
        seed: 11,
        ..RolloutParams::default()
    };
    for jobs in [1, 2] {
        write_all(
            &base.join(jobs.to_string()),
            &demo,
            "builtin:B",
            &params,
            &Variant::ALL,
            jobs,
        )
        .unwrap();
    }
    for name in [
        "summary.csv",
        "steps.csv",
        "rollouts.csv",
        "demo.csv",
        "manifest.json",
        "rollouts.svg",
        "rollouts.png",
    ] {
        let a = std::fs::read(base.join("1").join(name)).unwrap();
        let b = std::fs::read(base.join("2").join(name)).unwrap();
        assert!(a == b, "{name} differs between --jobs 1 and --jobs 2");
    }
    // A different seed gives different rollouts.
    let other = RolloutParams { seed: 12, ..params };
    write_all(
        &base.join("3"),
        &demo,
        "builtin:B",
        &other,
        &Variant::ALL,
        2,
    )
    .unwrap();
    assert_ne!(
        std::fs::read(base.join("1/rollouts.csv")).unwrap(),
        std::fs::read(base.join("3/rollouts.csv")).unwrap()
    );
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = temp_dir("cli");
    let out = dir.join("out");
    for args in [
        vec![
            "--demo".to_owned(),
            dir.join("missing.csv").display().to_string(),
        ],
        vec!["--rollouts".to_owned(), "0".to_owned()],
        vec!["--noise".to_owned(), "-1".to_owned()],
        vec!["--kernel".to_owned(), "cubic".to_owned()],
    ] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_rollouts"))
            .arg("--out")
            .arg(&out)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!out.exists(), "{args:?} left output behind");
    }
    // A malformed demonstration names its line.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x,y\n0,0,0\n0.1,zero,1\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rollouts"))
        .args(["--out"])
        .arg(&out)
        .arg("--demo")
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line 3"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Without its font a figure-writing process stops before any work, naming the file it needs
/// and the package that has it; with the font, the PNG is drawn from that one file.
#[test]
fn a_missing_figure_font_is_named_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("simple-font-{}", std::process::id()));
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rollouts"))
        .env("SIMPLE_FONT", "/nonexistent/NoSuchFont.ttf")
        .arg("--out")
        .arg(&out)
        .args(["--rollouts", "2", "--steps", "5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("/nonexistent/NoSuchFont.ttf") && err.contains("fonts-dejavu-core"),
        "{err}"
    );
    assert!(!out.exists(), "output was written without a font");
    let _ = std::fs::remove_dir_all(&dir);
}
