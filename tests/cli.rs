//! The `simple` binary as a user runs it: exit codes, messages, and no hang on bad input.

mod common;

use common::simple;

use std::io::Read;
use std::process::Stdio;
use std::time::{Duration, Instant};

fn temp_file(name: &str, contents: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("simple-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn model_check_summarises_a_model() {
    let path = temp_file("pendulum.xml", common::PENDULUM_AND_BOX);
    let out = simple()
        .args(["model", "check"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    for expected in [
        "nq 10",
        "nv 9",
        "nu 3",
        "nbody 5",
        "timestep    0.001 s",
        "integrator  implicit",
        "arm left    3 joints, 3 actuators, sites: left_ee",
    ] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
    assert!(!text.contains("arm right"));
}

/// MuJoCo's default error handler waits for Enter on stdin. With stdin held open, a hang would
/// keep the process alive; it must instead exit with code 2 and MuJoCo's message at once.
#[test]
fn bad_model_exits_2_with_the_line_number_even_with_stdin_open() {
    let path = temp_file(
        "bad.xml",
        "<mujoco>\n  <worldbody>\n    <body>\n      <geom size=\"0.1\"/>\n    </bodyx>\n  </worldbody>\n</mujoco>\n",
    );
    let mut child = simple()
        .args(["model", "check"])
        .arg(&path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _stdin_held_open = child.stdin.take();
    // A generous bound so that a loaded machine cannot fail the test; a hang never ends.
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("`simple model check` on a bad file hung with stdin open");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(status.code(), Some(2), "stderr: {stderr}");
    assert!(stderr.contains("Line number=3"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn missing_file_and_bad_arguments_exit_2() {
    let out = simple()
        .args(["model", "check", "/nonexistent/scene.xml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such file"));

    let out = simple().args(["model", "frobnicate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn help_explains_every_subcommand() {
    let out = simple().arg("--help").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Exit codes"), "{text}");
    let out = simple()
        .args(["model", "check", "--help"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("one-screen summary") && text.contains("<FILE>"),
        "{text}"
    );
}

const SCENES: [&str; 4] = ["dual_panda", "crate", "crate_high", "handover"];

fn scene_path(name: &str) -> std::path::PathBuf {
    common::repo_path(&format!("models/{name}.xml"))
}

#[test]
fn every_committed_scene_passes_model_check_with_both_arms() {
    for name in SCENES {
        let out = simple()
            .args(["model", "check"])
            .arg(scene_path(name))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains("arm left") && text.contains("arm right"),
            "{name}:\n{text}"
        );
        assert!(text.contains("left_flange, left_ee"), "{name}:\n{text}");
        assert!(
            !text.contains("warning"),
            "{name} compiles with warnings:\n{text}"
        );
    }
}

#[test]
fn model_fk_prints_base_and_world_frames() {
    let q = "0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483";
    let out = simple()
        .args(["model", "fk"])
        .arg(scene_path("dual_panda"))
        .args(["--arm", "left", "--q", q])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let num = |path: &[&str], i: usize| {
        let mut node = &v;
        for k in path {
            node = &node[*k];
        }
        node[i].as_f64().unwrap()
    };
    // The flange at the ready pose (modified-DH forward kinematics of the Franka docs' table), and the left base at y = −0.625 m.
    assert!((num(&["base", "flange", "pos"], 0) - 0.3069).abs() < 1e-3);
    assert!((num(&["base", "flange", "pos"], 2) - 0.5903).abs() < 1e-3);
    assert!((num(&["world", "flange", "pos"], 1) + 0.625).abs() < 1e-9);
    // R = [[.707, −.707, 0], [−.707, −.707, 0], [0, 0, −1]] is the quaternion
    // (0, ±0.924, ∓0.383, 0): a half turn about an axis in the x-y plane.
    assert!(num(&["base", "flange", "quat"], 0).abs() < 1e-9);
    assert!((num(&["base", "flange", "quat"], 1).abs() - 0.92388).abs() < 1e-4);
    // The plate's TCP is 5 cm below the flange, which points down.
    let dz = num(&["base", "flange", "pos"], 2) - num(&["base", "ee", "pos"], 2);
    assert!((dz - 0.05).abs() < 1e-9);

    // Bad input: six angles, an angle out of range, an unknown arm.
    for args in [
        vec!["--arm", "left", "--q", "0,0,0,0,0,0"],
        vec!["--arm", "left", "--q", "0,0,0,0,0,0,0"],
        vec!["--arm", "middle", "--q", q],
    ] {
        let out = simple()
            .args(["model", "fk"])
            .arg(scene_path("dual_panda"))
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
}

#[test]
fn model_info_reports_masses_limits_and_objects() {
    let out = simple()
        .args(["model", "info"])
        .arg(scene_path("crate"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 2);
    for arm in arms {
        let links = arm["links_mass_kg"].as_f64().unwrap();
        assert!((links - 16.69).abs() < 0.005);
        let total = arm["total_mass_kg"].as_f64().unwrap();
        assert!((total - links - 0.382).abs() < 1e-9, "plus the plate");
        let tau: Vec<f64> = arm["torque_limit_nm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(tau, [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
        assert_eq!(arm["joint_range_rad"][3][1].as_f64(), Some(-0.0698));
    }
    assert_eq!(v["objects"][0]["name"], "crate");
    assert_eq!(
        v["objects"][0]["mass_kg"].as_f64(),
        Some(simple_bimanual::scene::CRATE_MASS)
    );
    assert_eq!(v["targets"][0]["name"], "crate_place");
}

fn recordings() -> std::path::PathBuf {
    common::recordings_dir()
}

#[test]
fn teach_execute_and_correct_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("simple-cli-session-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wp = dir.join("waypoints.csv");
    std::fs::write(&wp, "x_m,y_m,z_m\n0.45,0.0,0.35\n0.5,-0.1,0.3\n").unwrap();
    let demo = dir.join("taught.npz");
    let out = simple()
        .args(["teach"])
        .arg(scene_path("dual_panda"))
        .args(["--arm", "right", "--seed", "4", "--path"])
        .arg(&wp)
        .arg("--out")
        .arg(&demo)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The taught .npz ends near the last waypoint (the hand pulled the arm there).
    let rec =
        simple_bimanual::policy::Recording::read(&demo, 30.0, simple_bimanual::robot::Side::Right)
            .unwrap();
    let end = rec.arms[0].1.positions.last().copied().unwrap();
    let d =
        ((end[0] - 0.5f64).powi(2) + (end[1] + 0.1f64).powi(2) + (end[2] - 0.3f64).powi(2)).sqrt();
    assert!(d < 0.02, "taught path ends {d} m from the last waypoint");

    let run = dir.join("run");
    let out = simple()
        .args(["execute"])
        .arg(scene_path("dual_panda"))
        .arg(format!("--demo=right={}", demo.display()))
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(run.join("trajectory.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,arm,x_m,y_m,z_m,qw,qx,qy,qz,goal_x_m,goal_y_m,goal_z_m,goal_qw,goal_qx,goal_qy,\
         goal_qz,k_lin_n_per_m,sigma,beta,time_belief_s,f_ext_n,gripper_m,goal_gripper_m,phase,\
         object_x_m,object_y_m,object_z_m"
    );
    assert!(text.lines().count() > 100);
    assert!(run.join("manifest.json").is_file() && run.join("executed.csv").is_file());

    let corrected = dir.join("corrected.csv");
    let out = simple()
        .args(["correct"])
        .arg(scene_path("dual_panda"))
        .arg(format!("--demo=right={}", demo.display()))
        .args(["--push", "right:0.5:2:0,18,0", "--out"])
        .arg(&corrected)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The corrected demonstration is the executed one pushed +y between 0.5 s and 2 s: the
    // hand's 18 N against the arm's 600 N/m holds it about 3 cm aside once the 0.5 s ramp is
    // in; before the push the two runs are the same motion.
    let read = |p: &std::path::Path| {
        let side = simple_bimanual::robot::Side::Right;
        simple_bimanual::policy::Recording::read(p, 30.0, side)
            .unwrap()
            .arm(side)
            .unwrap()
            .clone()
    };
    let (plain, pushed) = (read(&run.join("executed.csv")), read(&corrected));
    let aside = |from: f64, to: f64| {
        plain
            .times
            .iter()
            .zip(plain.positions.iter().zip(&pushed.positions))
            .filter(|(t, _)| **t >= from && **t <= to)
            .map(|(_, (a, b))| b[1] - a[1])
            .fold(0.0f64, |m, d| if d.abs() > m.abs() { d } else { m })
    };
    let during = aside(1.0, 2.0);
    assert!(during > 0.02, "pushed only {during} m aside");
    let before = aside(0.0, 0.45);
    assert!(before.abs() < 0.002, "{before} m apart before the push");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_demonstration_files_exit_2_and_write_nothing() {
    let dir = std::env::temp_dir().join(format!("simple-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = common::bad_recording_files();
    for (name, text, needle) in cases {
        let file = dir.join(name);
        std::fs::write(&file, text).unwrap();
        let out_dir = dir.join(format!("out-{name}"));
        let out = simple()
            .args(["execute"])
            .arg(scene_path("dual_panda"))
            .arg(format!("--demo=right={}", file.display()))
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle) && err.contains(name), "{name}: {err}");
        assert!(!out_dir.exists(), "{name}: output was written");
    }
    let out = simple()
        .args(["execute"])
        .arg(scene_path("dual_panda"))
        .arg(format!(
            "--demo=right={}",
            recordings().join("dual_last.npz").display()
        ))
        .args(["--rate", "-3", "--out"])
        .arg(dir.join("out-rate"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!dir.join("out-rate").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scene that loads but has no arms is bad input: exit 2, naming the missing joint and the
/// names an arm needs, and nothing written. (Regression: it used to exit 1.)
#[test]
fn execute_on_a_scene_without_arms_exits_2_and_names_what_an_arm_needs() {
    let dir = std::env::temp_dir().join(format!("simple-cli-noarm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("no_arms.xml");
    std::fs::write(
        &scene,
        "<mujoco><worldbody><geom type=\"plane\" size=\"1 1 0.1\"/></worldbody></mujoco>\n",
    )
    .unwrap();
    let out_dir = dir.join("out");
    let out = simple()
        .arg("execute")
        .arg(&scene)
        .arg(format!(
            "--demo=right={}",
            recordings().join("panda_right_last.npz").display()
        ))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for needle in [
        "left_joint1",
        "joint1..7",
        "motor1..7",
        "flange",
        "ee",
        "left_ and right_",
    ] {
        assert!(err.contains(needle), "missing {needle:?} in: {err}");
    }
    assert!(!out_dir.exists(), "output was written");
    std::fs::remove_dir_all(&dir).unwrap();
}
