//! Every study configurable from files and `--set`: a manifest given back as `--config` reruns
//! the study byte for byte, bad keys and types exit 2 naming the key, the file and line and the
//! nearest valid key, and scene parameters rebuild the scene.

mod common;

use common::{ok, scratch, simple};

use std::path::Path;
use std::process::Command;

use simple_bimanual::experiment::bimanual::crate_async::CrateAsync;
use simple_bimanual::experiment::{Plan, Study};
use simple_bimanual::io::layered::Layers;

/// Every file below `dir`, relative path → bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            if e.path().is_dir() {
                stack.push(e.path());
            } else {
                let rel = e.path().strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(e.path()).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn assert_same(a: &Path, b: &Path) {
    let (x, y) = (files(a), files(b));
    assert_eq!(
        x.iter().map(|f| &f.0).collect::<Vec<_>>(),
        y.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (p, q) in x.iter().zip(&y) {
        assert!(p.1 == q.1, "{} differs", p.0);
    }
}

#[test]
fn a_manifest_given_back_reruns_the_study_byte_for_byte() {
    let (a, b) = (scratch("a"), scratch("b"));
    ok(simple()
        .args(["run", "rollouts", "--quick", "--set", "rollouts=7"])
        .args([
            "--set",
            "policy.lambda_time_s=0.1",
            "--set",
            "perturbation.kind=hold",
        ])
        .arg("--out")
        .arg(&a)
        .output()
        .unwrap());
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["config"]["rollouts"], 7);
    assert_eq!(manifest["config"]["policy"]["lambda_time_s"], 0.1);
    ok(simple()
        .args(["run", "rollouts", "--config"])
        .arg(a.join("manifest.json"))
        .arg("--out")
        .arg(&b)
        .output()
        .unwrap());
    assert_same(&a, &b);
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_dual_arm_manifest_given_back_reruns_the_trial_byte_for_byte() {
    // crate_sync: the dual-arm task with the shortest trial (one execution: ~30 s of CPU here,
    // against ~110 s for the hand-over's).
    let (a, b) = (scratch("da"), scratch("db"));
    ok(simple()
        .args(["run", "crate_sync", "--set", "protocol.trials=1"])
        .args(["--set", "protocol.executions=1", "--set", "protocol.seed=3"])
        .args([
            "--set",
            "teacher.speed_m_per_s=0.09",
            "--jobs",
            "1",
            "--out",
        ])
        .arg(&a)
        .output()
        .unwrap());
    ok(Command::new(env!("CARGO_BIN_EXE_crate_sync"))
        .arg("--config")
        .arg(a.join("manifest.json"))
        .arg("--out")
        .arg(&b)
        .output()
        .unwrap());
    assert_same(&a, &b);
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn bad_keys_and_types_exit_2_naming_the_key_the_line_and_the_nearest_key() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.toml");
    std::fs::write(
        &cfg,
        "[protocol]\ntrials = 1\n\n[controller]\nstifness_linear_n_per_m = 400\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = simple()
        .args(["run", "crate_async", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("c.toml:5"), "{err}");
    assert!(err.contains("controller.stifness_linear_n_per_m"), "{err}");
    assert!(err.contains("controller.stiffness_linear_n_per_m"), "{err}");
    for (set, needle) in [
        ("controller.coupling=yes", "a boolean"),
        ("protocol.trials=2.5", "an integer"),
        ("policy.kernel=cubic", "unknown variant"),
        ("protcol.trials=2", "`protocol.trials`"),
        ("notakey", "KEY.PATH=VALUE"),
        // A person's range the wrong way round, or a comfort force of none (issue 32).
        (
            "people.look_s=[0.4,0.2]",
            "`people.look_s` must be [lo, hi]",
        ),
        (
            "people.comfort_force_n=[0.0,10.0]",
            "`people.comfort_force_n` must be positive",
        ),
        // A study of no trial, or a put-down spread below zero (both used to run, writing
        // empty tables or mirrored offsets).
        ("protocol.trials=0", "give at least 1"),
        ("protocol.executions=0", "give at least 1"),
        ("scene.start_jitter_m=-0.01", "not a number from 0 to 1"),
    ] {
        let o = simple()
            .args(["run", "crate_async", "--set", set, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
    }
    assert!(!out.exists(), "a bad configuration wrote output");
    let o = simple()
        .args(["run", "no_such_study", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("crate_async"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_named_ggp_setting_fixes_its_keys_and_custom_frees_them() {
    let print = |sets: &[&str]| {
        let mut c = simple();
        c.args(["run", "crate_async", "--print-config"]);
        for s in sets {
            c.args(["--set", s]);
        }
        c.output().unwrap()
    };
    // The study's default is the authors' code; naming the paper's text rewrites all four keys.
    let authors = ok(print(&[]));
    assert!(
        authors.contains("uncertainty = \"authors_code\"")
            && authors.contains("goal_lookahead = 3")
    );
    let text = ok(print(&["policy.uncertainty=paper_text"]));
    for key in [
        "time_cost_cap = 2.0",
        "sigma_threshold = 0.6321205588285577",
        "goal_lookahead = 1",
        "belief_update = \"goal_time\"",
    ] {
        assert!(text.contains(key), "no {key} in\n{text}");
    }
    // A key changed under a named setting would be silently overwritten: refused.
    let o = print(&["policy.goal_lookahead=2"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("\"custom\""), "{err}");
    let custom = ok(print(&[
        "policy.uncertainty=custom",
        "policy.goal_lookahead=2",
    ]));
    assert!(custom.contains("goal_lookahead = 2") && custom.contains("time_cost_cap = 1.0"));
}

#[test]
fn the_printed_configuration_reads_back_as_the_same_configuration() {
    let dir = scratch("print");
    std::fs::create_dir_all(&dir).unwrap();
    let first = ok(simple()
        .args([
            "run",
            "crate_sync",
            "--print-config",
            "--set",
            "scene.crate.mass_kg=2.5",
        ])
        .output()
        .unwrap());
    // Every section is there, with the unit in the keys.
    for key in [
        "[protocol]",
        "[policy]",
        "[controller]",
        "[execution]",
        "[teacher]",
        "[scene.crate]",
        "[task]",
        "stiffness_linear_n_per_m = 600.0",
        "coupling = true",
        "mass_kg = 2.5",
    ] {
        assert!(first.contains(key), "missing {key:?} in\n{first}");
    }
    std::fs::write(dir.join("printed.toml"), &first).unwrap();
    let second = ok(simple()
        .args(["run", "crate_sync", "--print-config", "--config"])
        .arg(dir.join("printed.toml"))
        .output()
        .unwrap());
    assert_eq!(first, second);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scene_parameters_rebuild_the_scene() {
    let plan = Plan {
        quick: true,
        seed: 0,
        log_rate_hz: 10.0,
    };
    let mut layers = Layers::new();
    layers.set("scene.crate.mass_kg=2.5").unwrap();
    layers.set("scene.crate.size_m=[0.3, 0.36, 0.3]").unwrap();
    layers.set("scene.pad_friction=0.8").unwrap();
    let config = layers.resolve(&CrateAsync.config(&plan)).unwrap();
    let model = CrateAsync.prepare(&config).unwrap();
    let body = model.body("crate").unwrap();
    assert!((model.body_mass(body) - 2.5).abs() < 1e-12);
    let half = model.geom_size(model.geom("crate_geom").unwrap());
    assert_eq!(half, [0.15, 0.18, 0.15]);
    // On the table: its centre is half its height up.
    assert!((model.body_pos(body)[2] - 0.15).abs() < 1e-12);
    // The default scene is the committed one.
    let default = CrateAsync.prepare(&CrateAsync.config(&plan)).unwrap();
    let committed =
        simple_bimanual::mujoco::Model::from_xml_file(common::repo_path("models/crate.xml"))
            .unwrap();
    let b = committed.body("crate").unwrap();
    assert_eq!(
        default.body_mass(default.body("crate").unwrap()),
        committed.body_mass(b)
    );
}
