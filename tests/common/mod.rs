//! What the integration tests share: the `simple` binary and scratch folders, small MJCF
//! models, the loaders' fuzzing harness ([`fuzz`]) and the LeRobot readers ([`lerobot`]).
#![allow(dead_code)]

pub mod fuzz;
pub mod lerobot;

/// A 3-link pendulum with motors, and a free box that falls onto a plane and tumbles against
/// the pendulum: enough joints, contacts and constraints to exercise a full step.
pub const PENDULUM_AND_BOX: &str = r#"
<mujoco model="pendulum_and_box">
  <option timestep="0.001" integrator="implicit"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="link1" pos="0 0 1">
      <joint name="left_joint1" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      <body name="link2" pos="0.3 0 0">
        <joint name="left_joint2" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
        <body name="link3" pos="0.3 0 0">
          <joint name="left_joint3" type="hinge" axis="0 0 1" damping="0.1"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.03" mass="0.5"/>
          <site name="left_ee" pos="0.2 0 0"/>
        </body>
      </body>
    </body>
    <body name="box" pos="0.4 0.0 0.3">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="box" size="0.05 0.05 0.05" mass="0.3"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="left_motor1" joint="left_joint1" ctrllimited="true" ctrlrange="-20 20"/>
    <motor name="left_motor2" joint="left_joint2" ctrllimited="true" ctrlrange="-20 20"/>
    <motor name="left_motor3" joint="left_joint3" ctrllimited="true" ctrlrange="-5 5"/>
  </actuator>
  <keyframe>
    <key name="bent" qpos="0.3 -0.6 0.2  0.4 0 0.3 1 0 0 0"/>
  </keyframe>
</mujoco>
"#;

/// Two boxes resting on a plane with a data stack far too small for their contacts: the model
/// loads and `mj_makeData` succeeds, but the first step raises "Stack overflow" in mju_error.
pub const STACK_TOO_SMALL: &str = r#"
<mujoco model="stack_too_small">
  <size nstack="300"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.05"><freejoint/><geom type="box" size="0.05 0.05 0.05"/></body>
    <body pos="0 0 0.2"><freejoint/><geom type="box" size="0.05 0.05 0.05"/></body>
  </worldbody>
</mujoco>
"#;

/// A small deterministic generator (SplitMix64) so tests draw the same "random" samples on
/// every run without depending on a random-number crate.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// Path of a committed file, relative to the crate root.
pub fn repo_path(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The SIMPLe authors' real two-arm recordings kept as test fixtures (MIT; see the folder's
/// `PROVENANCE.md`).
pub fn recordings_dir() -> std::path::PathBuf {
    repo_path("tests/data/simple-recordings")
}

/// Demonstration files with one problem each, as (file name, contents, a word the error must
/// contain): a missing column, a NaN, an empty file, and time that does not increase.
pub fn bad_recording_files() -> Vec<(&'static str, String, &'static str)> {
    let header = "t_s,x_m,y_m,z_m,qw,qx,qy,qz,gripper_m\n";
    let row = |t: f64| format!("{t},0.5,0,0.4,0,1,0,0,0\n");
    vec![
        (
            "missing_column.csv",
            "t_s,x_m,y_m,qw,qx,qy,qz,gripper_m\n0,0,0,1,0,0,0,0\n".to_owned(),
            "z_m",
        ),
        (
            "nan.csv",
            format!("{header}{}0.1,nan,0,0.4,0,1,0,0,0\n", row(0.0)),
            "finite",
        ),
        ("empty.csv", String::new(), ""),
        (
            "time.csv",
            format!("{header}{}{}", row(0.2), row(0.1)),
            "time",
        ),
    ]
}

/// The `simple` binary of this build.
pub fn simple() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_simple"))
}

/// A fresh path in the temporary folder for this test binary's `name`, not yet created (removed
/// if a run of the same process id left it).
pub fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "simple-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// [`scratch`], created empty.
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let d = scratch(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cmd` to its end (a command that cannot start panics).
#[allow(dead_code)]
pub fn run(cmd: &mut std::process::Command) -> std::process::Output {
    cmd.output().unwrap()
}

/// The stdout of a process that must have exited 0 (else the test fails with its stderr).
#[allow(dead_code)]
pub fn ok(out: impl std::borrow::Borrow<std::process::Output>) -> String {
    let out = out.borrow();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A finished process's stdout and stderr, one after the other.
pub fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// ffprobe's JSON for the first video stream of `path`, its frames counted: `entries` is
/// `-show_entries` (e.g. `stream=nb_read_frames,width,height`). Panics with ffprobe's message
/// when it fails.
#[allow(dead_code)]
pub fn ffprobe(path: &std::path::Path, entries: &str) -> serde_json::Value {
    let out = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", entries])
        .args(["-of", "json"])
        .arg(path)
        .output()
        .expect("ffprobe (Debian's ffmpeg package; ./scripts/setup installs it)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The cells of column `name` of the CSV at `path`, row by row (the test fails if the file or
/// the column is missing).
pub fn csv_column(path: &std::path::Path, name: &str) -> Vec<String> {
    let mut table = csv::Reader::from_path(path).unwrap();
    let k = table
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{}: no column `{name}`", path.display()));
    table.records().map(|r| r.unwrap()[k].to_owned()).collect()
}
