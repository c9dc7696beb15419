//! Replays: what a run logs for `simple render` (the scene's full qpos at the log's instants)
//! puts the arms exactly where the logged trajectory says, and `simple render` turns a run
//! folder into a video with the frame count and size asked for, or PNG frames; bad input exits
//! 2 and writes nothing, a missing ffmpeg exits 1 naming the package.

mod common;

use common::{ok, simple};

use std::path::{Path, PathBuf};

use simple_bimanual::execution::replay::{read_qpos_csv, read_trajectory_csv};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::robot::Side;

/// A short taught demonstration of the right arm, executed: the run folder.
fn executed_run(dir: &Path) -> PathBuf {
    let wp = dir.join("waypoints.csv");
    std::fs::write(&wp, "x_m,y_m,z_m\n0.45,0.0,0.35\n0.5,-0.05,0.3\n").unwrap();
    let demo = dir.join("taught.csv");
    let scene = common::repo_path("models/dual_panda.xml");
    ok(simple()
        .arg("teach")
        .arg(&scene)
        .args(["--arm", "right", "--path"])
        .arg(&wp)
        .arg("--out")
        .arg(&demo)
        .output()
        .unwrap());
    let run = dir.join("run");
    ok(simple()
        .arg("execute")
        .arg(&scene)
        .arg(format!("--demo=right={}", demo.display()))
        .args(["--log-rate", "20", "--out"])
        .arg(&run)
        .output()
        .unwrap());
    run
}

/// ffprobe's count of decoded frames and the stream's size.
fn probe(path: &Path) -> (u64, u32, u32) {
    let json = common::ffprobe(path, "stream=nb_read_frames,width,height");
    let s = &json["streams"][0];
    (
        s["nb_read_frames"].as_str().unwrap().parse().unwrap(),
        s["width"].as_u64().unwrap() as u32,
        s["height"].as_u64().unwrap() as u32,
    )
}

#[test]
fn a_run_replays_where_it_logged_and_renders_the_frames_asked_for() {
    let dir = common::scratch_dir("run");
    let run = executed_run(&dir);
    let model = Model::from_xml_file(common::repo_path("models/dual_panda.xml")).unwrap();

    // The qpos frames are at the log's instants, and putting the scene at a frame's qpos puts
    // the right arm's tool centre point where trajectory.csv logged it. A logged pose is the
    // state the controller read at the start of the last control step, 1 ms before the row's
    // time, while the frame is the state at that time: so the logged pose is carried 1 ms
    // forward at the velocity between the rows before and after it (50 ms each way; the
    // central difference is the velocity at the row to within jerk × (50 ms)² / 6, which over
    // 1 ms is far below 1e-6 m, while the one-sided difference to the next row would be off by
    // the acceleration × 25 ms, 2.5e-5 m per m/s² over 1 ms). Tolerance, per coordinate (the
    // log rounds each coordinate on its own, so the distance could reach √3 times this): the
    // log's rounding (0.05 mm, and 2 % of it through the extrapolation) plus what the qpos
    // rounding (1e-6 rad on 7 joints, levers under 1.2 m) can move the TCP, 0.01 mm.
    let frames = read_qpos_csv(&run.join("qpos.csv"), &model).unwrap();
    let log = read_trajectory_csv(&run.join("trajectory.csv")).unwrap();
    let right: Vec<_> = log.iter().filter(|r| r.arm == Side::Right).collect();
    assert_eq!(frames.len(), right.len());
    assert!(frames.len() > 40, "only {} frames", frames.len());
    let ee = model.site("right_ee").unwrap();
    let mut data = Data::new(&model).unwrap();
    let mut worst = 0.0f64;
    let dt = model.timestep();
    for (k, (f, r)) in frames.iter().zip(&right).enumerate() {
        assert_eq!(f.t_s, r.t_s);
        let Some(next) = right.get(k + 1) else {
            break;
        };
        data.qpos_mut().copy_from_slice(&f.qpos);
        data.forward().unwrap();
        let p = data.site_pos(ee);
        let prev = if k > 0 { right[k - 1] } else { r };
        let w = dt / (next.t_s - prev.t_s);
        // Per coordinate: the log rounds each to 0.1 mm on its own.
        let d = (0..3)
            .map(|i| (p[i] - (r.pos[i] + w * (next.pos[i] - prev.pos[i]))).abs())
            .fold(0.0f64, f64::max);
        worst = worst.max(d);
    }
    assert!(
        worst < 6e-5,
        "replayed TCP up to {worst} m from the log in a coordinate"
    );
    // The arm moved, so the check above was not of a still scene.
    let travel = (0..3)
        .map(|k| (right[0].pos[k] - right.last().unwrap().pos[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(travel > 0.03, "the right arm moved only {travel} m");

    // The video: one frame at the first instant, then one every speed / fps simulated seconds.
    let (t0, t1) = (frames[0].t_s, frames.last().unwrap().t_s);
    let (speed, fps) = (3.0, 10.0);
    let expected = ((t1 - t0) / speed * fps + 1e-9).floor() as u64 + 1;
    let video = dir.join("run.mp4");
    let pngs = dir.join("frames");
    let text = ok(simple()
        .arg("render")
        .arg(&run)
        .arg("--out")
        .arg(&video)
        .arg("--frames")
        .arg(&pngs)
        .args(["--resolution", "320x240", "--speed", "3", "--fps", "10"])
        .args(["--camera", "side"])
        .output()
        .unwrap());
    assert!(
        text.contains(&format!("rendered {expected} frames")),
        "{text}"
    );
    assert_eq!(probe(&video), (expected, 320, 240));
    let mut names: Vec<String> = std::fs::read_dir(&pngs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len() as u64, expected);
    assert_eq!(names[0], "frame_00000.png");
    let decoder = png::Decoder::new(std::fs::File::open(pngs.join(&names[0])).unwrap());
    let info = decoder.read_info().unwrap().info().clone();
    assert_eq!((info.width, info.height), (320, 240));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_render_input_exits_2_and_writes_nothing_and_a_missing_ffmpeg_is_named() {
    let dir = common::scratch_dir("bad");
    let run = executed_run(&dir);
    let out_path = dir.join("out.mp4");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--resolution".into(), "321x240".into()], "both even"),
        (vec!["--speed".into(), "0".into()], "speed"),
        (
            vec!["--camera".into(), "ceiling".into()],
            "front, top, side, left, right",
        ),
        (vec!["--fps".into(), "0".into()], "fps"),
    ];
    for (args, needle) in cases {
        let o = simple()
            .arg("render")
            .arg(&run)
            .arg("--out")
            .arg(&out_path)
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out_path.exists());
    }
    // Not a run folder: its missing file is named.
    let o = simple()
        .arg("render")
        .arg(&dir)
        .arg("--out")
        .arg(&out_path)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("manifest.json"));
    // A qpos.csv of another scene: the first column that differs is named.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    for f in ["manifest.json", "trajectory.csv"] {
        std::fs::copy(run.join(f), other.join(f)).unwrap();
    }
    std::fs::write(other.join("qpos.csv"), "t_s,crate_free_x_m\n0,0\n").unwrap();
    let o = simple()
        .arg("render")
        .arg(&other)
        .arg("--out")
        .arg(&out_path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("column 2") && err.contains("another scene"),
        "{err}"
    );
    assert!(!out_path.exists());

    // Without ffmpeg in PATH: exit 1, the package named, no video, nothing rendered in vain.
    let empty = dir.join("no-programs");
    std::fs::create_dir_all(&empty).unwrap();
    let o = simple()
        .env("PATH", &empty)
        .arg("render")
        .arg(&run)
        .arg("--out")
        .arg(&out_path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("not installed") && err.contains("ffmpeg"),
        "{err}"
    );
    assert!(!out_path.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
