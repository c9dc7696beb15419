//! The `simple` binary as a user runs it: exit codes, messages, and no hang on bad input.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn simple() -> Command {
    Command::new(env!("CARGO_BIN_EXE_simple"))
}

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
