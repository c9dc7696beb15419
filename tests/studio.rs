//! `simple studio` in a real window on the X display in DISPLAY, or on a virtual X server
//! (Xvfb, which `scripts/setup` installs) that the test starts itself when DISPLAY is unset:
//! xdotool double-clicks the right hand where the `front` camera's projection puts it,
//! starts a recording, pulls the hand up with Ctrl + right drag in stepped moves, stops the
//! recording, releases and saves. The saved demonstration moved by what the mouse asked, and
//! a screenshot taken during the drag differs from one before it where the hand was, and
//! nowhere else.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::policy::Recording;
use simple_bimanual::robot::{panda, Side};

const W: u32 = 1280;
const H: u32 = 720;
/// The drag: six moves of 10 pixels up.
const STEPS: i64 = 6;
const STEP_PX: i64 = 10;

/// A virtual X server the test started, stopped when dropped (SIGTERM, so that it removes its
/// lock file and socket; SIGKILL only if it has not gone within 5 s).
struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = Command::new("kill").arg(self.0.id().to_string()).status();
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(5) {
            if matches!(self.0.try_wait(), Ok(Some(_))) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The X display to test on: DISPLAY if set, else a virtual X server started here on a free
/// display (`-displayfd` has Xvfb pick one and print its number once it accepts clients; it
/// must within 30 s), with DISPLAY set for the studio and xdotool.
fn display() -> (String, Option<Xvfb>) {
    if let Some(d) = std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) {
        return (d, None);
    }
    let size = format!("{W}x{H}x24");
    let log = std::env::temp_dir().join(format!("simple-studio-xvfb-{}.log", std::process::id()));
    let mut child = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", &size, "-nolisten", "tcp"])
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap_or_else(|e| {
            panic!("DISPLAY is not set and Xvfb did not start: {e} (./scripts/setup installs it)")
        });
    let stdout = child.stdout.take().unwrap();
    let xvfb = Xvfb(child);
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
    let number = line.trim();
    assert!(
        !number.is_empty() && number.bytes().all(|b| b.is_ascii_digit()),
        "Xvfb gave no display number within 30 s (it printed {line:?}); its log:\n{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    let display = format!(":{number}");
    // The only test of this binary: nothing else reads the environment concurrently.
    std::env::set_var("DISPLAY", &display);
    (display, Some(xvfb))
}

fn run(program: &str, args: &[&str]) {
    let o = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e} (./scripts/setup installs it)"));
    assert!(
        o.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn xdotool(args: &[&str]) {
    run("xdotool", args);
}

/// A screenshot of the whole screen (ImageMagick's `import`), decoded to RGB rows.
fn screenshot(path: &Path) -> (u32, u32, Vec<u8>) {
    run(
        "import",
        &["-window", "root", "-depth", "8", path.to_str().unwrap()],
    );
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let rgb: Vec<u8> = buf[..info.buffer_size()]
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

/// The share of pixels within `r` of (x, y) whose colour changed clearly between two
/// screenshots (sum of channel differences above 48: far above encoding noise, far below arm
/// against table).
fn changed_share(a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>), x: i64, y: i64, r: i64) -> f64 {
    let (w, h) = (i64::from(a.0), i64::from(a.1));
    let mut changed = 0;
    let mut total = 0;
    for py in (y - r).max(0)..(y + r).min(h) {
        for px in (x - r).max(0)..(x + r).min(w) {
            let i = 3 * (py * w + px) as usize;
            let d: i32 = (0..3)
                .map(|k| (i32::from(a.2[i + k]) - i32::from(b.2[i + k])).abs())
                .sum();
            total += 1;
            if d > 48 {
                changed += 1;
            }
        }
    }
    changed as f64 / f64::from(total.max(1))
}

/// The studio's stderr, line by line, with what was read so far.
struct Log {
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Log {
    /// The next line containing `needle` (a guard of 60 s against a hang, not a timing).
    fn wait_for(&mut self, needle: &str) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(needle) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "the studio never printed {needle:?}; it printed:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }
}

/// Numbers in `text` after `after`, e.g. the three of "reference at 0.1 0.2 0.3 m".
fn numbers_after(text: &str, after: &str, n: usize) -> Vec<f64> {
    let rest = &text[text
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} in {text:?}"))
        + after.len()..];
    let v: Vec<f64> = rest
        .split(|c: char| c.is_whitespace() || c == ';' || c == ',')
        .filter_map(|t| t.parse().ok())
        .take(n)
        .collect();
    assert_eq!(v.len(), n, "{text:?}");
    v
}

struct Studio(Child);

impl Drop for Studio {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn dragging_the_right_hand_while_recording_moves_the_saved_demonstration() {
    let (display, _xvfb) = display();
    let dir: PathBuf =
        std::env::temp_dir().join(format!("simple-studio-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();

    // Where the right hand is, by the pinhole model of the front camera (the studio starts
    // from that view): its centre of mass at the ready pose, f = (H / 2) / tan(fovy / 2).
    let scene = common::repo_path("models/dual_panda.xml");
    let model = Model::from_xml_file(&scene).unwrap();
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    data.forward().unwrap();
    let cam = model.camera("front").unwrap();
    let (cpos, cmat) = (data.camera_pos(cam), data.camera_mat(cam));
    let hand = model.site_body(model.site("right_ee").unwrap());
    let com0 = Vector3::from(data.body_com(hand));
    let v = com0 - Vector3::from(cpos);
    let axis = |i: usize| cmat[i] * v.x + cmat[3 + i] * v.y + cmat[6 + i] * v.z;
    let depth = -axis(2);
    let tan_half = (model.camera_fovy(cam).to_radians() / 2.0).tan();
    let f = f64::from(H) / 2.0 / tan_half;
    let (px, py) = (
        f64::from(W) / 2.0 + f * axis(0) / depth,
        f64::from(H) / 2.0 - f * axis(1) / depth,
    );
    let (x, y) = (px.round() as i64, py.round() as i64);

    let save = dir.join("dragged.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_simple"))
        .arg("studio")
        .arg(&scene)
        .args(["--size", &format!("{W}x{H}"), "--save"])
        .arg(&save)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut studio = Studio(child);
    let stderr = studio.0.stderr.take().unwrap();
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            eprintln!("{line}");
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut log = Log {
        lines: rx,
        seen: Vec::new(),
    };
    eprintln!("studio test on DISPLAY={display}; right hand expected at pixel {px:.1} {py:.1}");
    // The studio's own projection of the hand agrees with the pinhole model.
    let at = log.wait_for("right hand (right_plate) at pixel");
    let p = numbers_after(&at, "at pixel", 2);
    assert!(
        (p[0] - px).abs() <= 1.5 && (p[1] - py).abs() <= 1.5,
        "the studio puts the hand at {p:?}, the projection at {px:.1} {py:.1}"
    );
    log.wait_for("studio: ready");
    xdotool(&["search", "--sync", "--name", "simple studio"]);

    // Select: a double click on the hand.
    xdotool(&["mousemove", &x.to_string(), &y.to_string()]);
    xdotool(&["click", "--repeat", "2", "--delay", "80", "1"]);
    log.wait_for("selected the right hand (right_plate)");
    xdotool(&["key", "r"]);
    log.wait_for("recording at 30 Hz");
    let before = screenshot(&dir.join("before.png"));
    assert_eq!((before.0, before.1), (W, H), "the screen must be {W}x{H}");

    // Pull: Ctrl + right button, then stepped moves up.
    xdotool(&["keydown", "ctrl"]);
    xdotool(&["mousedown", "3"]);
    let start = log.wait_for("pulling the right hand; spring reference at");
    let ref0 = numbers_after(&start, "reference at", 3);
    for i in 1..=STEPS {
        xdotool(&["mousemove", &x.to_string(), &(y - STEP_PX * i).to_string()]);
        std::thread::sleep(Duration::from_millis(150));
    }
    std::thread::sleep(Duration::from_millis(500));
    let during = screenshot(&dir.join("during.png"));
    // Let the hand come to rest on the spring (two real-time reports: at least 2 s).
    log.wait_for("real-time factor");
    log.wait_for("real-time factor");
    xdotool(&["key", "r"]);
    let stopped = log.wait_for("recording stopped");
    xdotool(&["mouseup", "3"]);
    xdotool(&["keyup", "ctrl"]);
    let released = log.wait_for("released; spring reference at");
    let ref1 = numbers_after(&released, "reference at", 3);
    let q = numbers_after(&released, "right arm joints", 7);
    xdotool(&["key", "s"]);
    log.wait_for("saved");
    xdotool(&["key", "ctrl+q"]);
    let status = studio.0.wait().unwrap();
    assert!(status.success(), "the studio exited with {status}");
    eprintln!("{stopped}");

    // The spring's reference moved as MuJoCo's viewer moves it: straight up by the mouse's
    // share of the window height times the view's height at the hand's depth,
    // Δz = (60 / 720) · depth · 2 tan(fovy / 2).
    let dz = (STEPS * STEP_PX) as f64 / f64::from(H) * depth * 2.0 * tan_half;
    let dref = Vector3::from([ref1[0] - ref0[0], ref1[1] - ref0[1], ref1[2] - ref0[2]]);
    eprintln!("reference moved {dref:?}, expected 0 0 {dz:.4} m");
    assert!(
        dref.xy().norm() < 1e-4,
        "the reference moved sideways: {dref:?}"
    );
    assert!(
        (dref.z - dz).abs() < 0.01 * dz,
        "reference up {} m, expected {dz}",
        dref.z
    );

    // The saved demonstration: the right hand's centre of mass (the point the spring pulls,
    // from the recorded tool pose and the hand's fixed geometry) moved by the reference's
    // displacement, to within what joint friction can hold against the spring. At rest,
    // Jᵀ F = τ_friction with |τ_i| ≤ the Panda's friction loss f_i and F = k e, so
    // |e| ≤ ‖f‖ / (k σ_min(J)), J the hand's 3 × 7 positional Jacobian at the final joint
    // angles and k MuJoCo's perturbation spring constant (visual stiffness × the hand's mass).
    let rec = Recording::read(&save, 30.0, Side::Right).unwrap();
    let demo = rec.arm(Side::Right).unwrap();
    let n = demo.len();
    assert!(n > 60, "only {n} samples");
    let base_q = data.body_quat(model.body("right_link0").unwrap());
    let base_rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        base_q[0], base_q[1], base_q[2], base_q[3],
    ));
    let ee = model.site("right_ee").unwrap();
    let tcp0 = Vector3::from(data.site_pos(ee));
    let m = data.site_mat(ee);
    let r0 = nalgebra::Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
    let com_in_site = r0.transpose() * (com0 - tcp0);
    let com_at = |k: usize| {
        let o = demo.orientations.as_ref().unwrap()[k];
        let rot = base_rot
            * UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o[0], o[1], o[2], o[3]));
        base_rot * Vector3::from(demo.positions[k]) + rot * com_in_site
    };
    let moved = com_at(n - 1) - com_at(0);
    // At rest at the end: the last 0.3 s of the recording moved the hand by under 1 mm.
    let settle = (com_at(n - 1) - com_at(n - 10)).norm();
    assert!(settle < 1e-3, "the hand still moved {settle} m at the end");

    let mut q_full = data.qpos().to_vec();
    let arm_q0 = model.joint_qpos_adr(model.joint("right_joint1").unwrap());
    q_full[arm_q0..arm_q0 + 7].copy_from_slice(&q);
    data.qpos_mut().copy_from_slice(&q_full);
    data.forward().unwrap();
    let mut jacp = vec![0.0; 3 * model.nv()];
    data.jac(hand, data.body_com(hand), Some(&mut jacp), None)
        .unwrap();
    let dof0 = model.joint_dof_adr(model.joint("right_joint1").unwrap());
    let j = DMatrix::from_fn(3, 7, |r, c| jacp[r * model.nv() + dof0 + c]);
    let sigma_min = j.singular_values().min();
    let friction = panda::JOINT_FRICTION_LOSS
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    let k = model.perturbation_stiffness(hand);
    let bound = friction / (k * sigma_min);
    let error = (moved - dref).norm();
    eprintln!(
        "hand moved {moved:?} (reference {dref:?}): error {error:.4} m, friction bound \
         {bound:.4} m (k = {k:.0} N/m, σ_min(J) = {sigma_min:.3} m, ‖f‖ = {friction:.3} Nm)"
    );
    assert!(
        error <= bound,
        "the hand moved {moved:?}, the reference {dref:?}: {error} m apart, more than the \
         {bound} m friction can hold"
    );
    // The left arm was not touched.
    let left = rec.arm(Side::Left).unwrap();
    let l0 = Vector3::from(left.positions[0]);
    let l1 = Vector3::from(left.positions[n - 1]);
    assert!(
        (l1 - l0).norm() < 1e-3,
        "the left hand moved {}",
        (l1 - l0).norm()
    );

    // The screenshots: the hand's pixels changed (it left), a patch of the table far from
    // both arms and the overlay did not.
    let at_hand = changed_share(&before, &during, x, y, 12);
    let elsewhere = changed_share(&before, &during, 200, 420, 20);
    eprintln!("changed pixels: {at_hand:.2} at the hand, {elsewhere:.3} elsewhere");
    assert!(at_hand > 0.3, "only {at_hand} of the hand's pixels changed");
    assert!(
        elsewhere < 0.01,
        "{elsewhere} of an untouched patch changed"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
