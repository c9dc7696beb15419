//! `simple export lerobot`: every file of the dataset read back with arrow-rs and checked
//! against what the format requires and against the source runs. The fixture is the
//! hand-over scene, whose Panda hands point down (w ≈ 0): a kinesthetic demonstration of the
//! right arm (`simple teach --run`) and its autonomous execution (`simple execute`), both
//! logged at 50 Hz and exported at 25 fps, so that frame k falls on logged row 2k.

mod common;

use common::{ok, run, simple};

use std::path::{Path, PathBuf};

use arrow_array::{Array, BooleanArray, Float32Array, Int64Array, RecordBatch};
use arrow_schema::DataType;
use common::lerobot::{col, dot, json, read, rows, vector};
use simple_bimanual::execution::replay::read_trajectory_csv;
use simple_bimanual::robot::Side;

const FPS: u32 = 25;

/// A fresh folder under cargo's scratch space for integration tests (target/tmp): the shared
/// fixture outlives every test, so it is left there for the next run to replace.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("simple-lerobot-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The two run folders: the demonstration (taught with the hand pointing down) and its
/// execution.
fn fixture(dir: &Path) -> (PathBuf, PathBuf) {
    let scene = common::repo_path("models/handover.xml");
    let wp = dir.join("waypoints.csv");
    std::fs::write(
        &wp,
        "x_m,y_m,z_m\n0.45,0.0,0.35\n0.5,-0.08,0.3\n0.45,0.05,0.4\n",
    )
    .unwrap();
    let taught = dir.join("taught");
    ok(run(simple()
        .arg("teach")
        .arg(&scene)
        .args(["--arm", "right", "--path"])
        .arg(&wp)
        .arg("--out")
        .arg(dir.join("taught.csv"))
        .args(["--log-rate", "50", "--run"])
        .arg(&taught)));
    let executed = dir.join("executed");
    ok(run(simple()
        .arg("execute")
        .arg(&scene)
        .arg(format!("--demo=right={}", dir.join("taught.csv").display()))
        .args(["--log-rate", "50", "--out"])
        .arg(&executed)));
    (taught, executed)
}

fn export(runs: &[&Path], out: &Path, fps: u32, extra: &[&str]) -> std::process::Output {
    run(simple()
        .args(["export", "lerobot"])
        .args(runs)
        .arg("--out")
        .arg(out)
        .args(["--fps", &fps.to_string()])
        .args(extra))
}

/// numpy's default quantile of sorted values.
fn quantile(x: &[f64], q: f64) -> f64 {
    let h = (x.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(x.len() - 1);
    x[lo] + (h - lo as f64) * (x[hi] - x[lo])
}

/// ffprobe's decoded frame count, start time, codec, pixel format and key-frame flags.
fn probe(path: &Path) -> (u64, f64, String, String, Vec<bool>) {
    let j = common::ffprobe(
        path,
        "stream=nb_read_frames,start_time,codec_name,pix_fmt:frame=key_frame",
    );
    let s = &j["streams"][0];
    let keys = j["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["key_frame"] == 1)
        .collect();
    (
        s["nb_read_frames"].as_str().unwrap().parse().unwrap(),
        s["start_time"].as_str().unwrap().parse().unwrap(),
        s["codec_name"].as_str().unwrap().to_owned(),
        s["pix_fmt"].as_str().unwrap().to_owned(),
        keys,
    )
}

/// The exported fixture, made once for every test of this file: the runs, the dataset, and
/// its data and episodes tables read back.
struct Fixture {
    taught: PathBuf,
    executed: PathBuf,
    out: PathBuf,
    meta: parquet::file::metadata::ParquetMetaData,
    data: RecordBatch,
    episodes: RecordBatch,
}

impl Fixture {
    /// Each episode's first row and its length.
    fn spans(&self) -> Vec<(usize, usize)> {
        let from: &Int64Array = col(&self.episodes, "dataset_from_index");
        let length: &Int64Array = col(&self.episodes, "length");
        (0..from.len())
            .map(|e| (from.value(e) as usize, length.value(e) as usize))
            .collect()
    }
}

fn exported() -> &'static Fixture {
    static FIXTURE: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = scratch("roundtrip");
        let (taught, executed) = fixture(&dir);
        let out = dir.join("dataset");
        ok(export(
            &[&taught, &executed],
            &out,
            FPS,
            &["--resolution", "64x48", "--camera", "front,top"],
        ));
        let (meta, data) = read(&out.join("data/chunk-000/file-000.parquet"));
        let (_, episodes) = read(&out.join("meta/episodes/chunk-000/file-000.parquet"));
        Fixture {
            taught,
            executed,
            out,
            meta,
            data,
            episodes,
        }
    })
}

/// The log is sign-continuous where a w ≥ 0 rule flips; info.json's features are the data
/// file's columns, with lerobot's types; one row group per episode; contiguous episode
/// offsets; indices; timestamp = frame_index / fps bit for bit.
#[test]
fn the_log_and_the_dataset_layout_are_what_lerobot_requires() {
    let f = exported();

    // The log itself: sign-continuous, although a w ≥ 0 rule would have flipped it (the
    // hand points down: this fixture is the case the rule broke).
    let log = read_trajectory_csv(&f.taught.join("trajectory.csv")).unwrap();
    let right = rows(&log, Side::Right);
    let flips = right
        .windows(2)
        .filter(|w| {
            let canon = |q: [f64; 4]| if q[0] < 0.0 { q.map(|v| -v) } else { q };
            dot(&canon(w[0].quat), &canon(w[1].quat)) < 0.0
        })
        .count();
    assert!(
        flips >= 1,
        "the fixture's hand never crosses w = 0: it tests nothing"
    );
    assert!(right.windows(2).all(|w| dot(&w[0].quat, &w[1].quat) >= 0.0));

    // info.json: the totals, and its non-video features are exactly the data file's columns.
    let info = json(&f.out.join("meta/info.json"));
    assert_eq!(info["codebase_version"], "v3.0");
    assert_eq!(info["fps"], FPS);
    let (meta, data, episodes) = (&f.meta, &f.data, &f.episodes);
    let total = data.num_rows();
    assert_eq!(info["total_frames"], total);
    assert_eq!(info["total_episodes"], 2);
    let features = info["features"].as_object().unwrap();
    let mut plain: Vec<&str> = features
        .iter()
        .filter(|(_, f)| f["dtype"] != "video")
        .map(|(k, _)| k.as_str())
        .collect();
    let mut columns: Vec<&str> = data
        .schema_ref()
        .fields()
        .iter()
        .map(|f| f.name().as_str())
        .collect();
    plain.sort();
    columns.sort();
    assert_eq!(plain, columns);
    assert!(features.keys().all(|k| !k.contains('/')));
    // The hand-over arms have grippers: 8 entries per arm.
    assert_eq!(features["observation.state"]["shape"][0], 16);

    // Types as lerobot's own writer makes them.
    let ty = |k: &str| {
        data.schema_ref()
            .field_with_name(k)
            .unwrap()
            .data_type()
            .clone()
    };
    for (k, n) in [
        ("observation.state", 16),
        ("action", 16),
        ("simple.joint_pos", 14),
        ("simple.sigma", 2),
    ] {
        match ty(k) {
            DataType::FixedSizeList(f, len) => {
                assert!(len == n && *f.data_type() == DataType::Float32, "{k}")
            }
            other => panic!("{k} is {other}"),
        }
    }
    match ty("simple.policy_active") {
        DataType::FixedSizeList(f, 2) => assert_eq!(*f.data_type(), DataType::Boolean),
        other => panic!("simple.policy_active is {other}"),
    }
    assert_eq!(ty("next.done"), DataType::Boolean);
    assert_eq!(ty("timestamp"), DataType::Float32);
    for k in ["frame_index", "episode_index", "index", "task_index"] {
        assert_eq!(ty(k), DataType::Int64, "{k}");
    }
    assert_eq!(
        data.columns().iter().map(|c| c.null_count()).sum::<usize>(),
        0
    );

    // One row group per episode; the episodes table's offsets are contiguous and match.
    let from: &Int64Array = col(episodes, "dataset_from_index");
    let to: &Int64Array = col(episodes, "dataset_to_index");
    let length: &Int64Array = col(episodes, "length");
    assert_eq!(meta.num_row_groups(), 2);
    assert_eq!(meta.file_metadata().num_rows() as usize, total);
    for e in 0..2 {
        assert_eq!(meta.row_group(e).num_rows(), length.value(e));
        assert_eq!(to.value(e) - from.value(e), length.value(e));
    }
    assert_eq!(from.value(0), 0);
    assert_eq!(to.value(0), from.value(1));
    assert_eq!(to.value(1) as usize, total);

    // Indices, and timestamp = frame_index / fps as float32, bit for bit.
    let (index, frame, episode): (&Int64Array, &Int64Array, &Int64Array) = (
        col(data, "index"),
        col(data, "frame_index"),
        col(data, "episode_index"),
    );
    let ts: &Float32Array = col(data, "timestamp");
    let done: &BooleanArray = col(data, "next.done");
    for i in 0..total {
        let e = episode.value(i) as usize;
        let k = i as i64 - from.value(e);
        assert_eq!((index.value(i), frame.value(i)), (i as i64, k));
        assert_eq!(
            ts.value(i).to_bits(),
            ((k as f64 / f64::from(FPS)) as f32).to_bits()
        );
        assert_eq!(done.value(i), i as i64 + 1 == to.value(e));
    }
}

/// Frame k is the run's execution row 2k (50 Hz log, 25 fps): positions, orientations and
/// grippers as logged, the action the next frame's state (demonstration) or the commanded
/// attractor (execution), every quaternion in the hemisphere of the one before.
#[test]
fn the_values_are_the_runs_logged_rows_and_sign_continuous() {
    let f = exported();
    let (data, spans) = (&f.data, f.spans());

    // Values: frame k is the run's execution row 2k (50 Hz log, 25 fps).
    for (e, run_dir) in [&f.taught, &f.executed].into_iter().enumerate() {
        let log = read_trajectory_csv(&run_dir.join("trajectory.csv")).unwrap();
        let arms = [rows(&log, Side::Left), rows(&log, Side::Right)];
        let n = spans[e].1;
        assert_eq!(
            n,
            (arms[1].len() - 1) / 2 + 1,
            "episode {e}: one frame per two rows"
        );
        for k in 0..n {
            let i = spans[e].0 + k;
            let state = vector(data, "observation.state", i);
            let action = vector(data, "action", i);
            for a in 0..2 {
                let row = &arms[a][2 * k];
                let s = &state[8 * a..8 * a + 8];
                assert_eq!(
                    &s[..3],
                    &row.pos.map(|v| v as f32)[..],
                    "episode {e} frame {k}"
                );
                // The logged quaternion (4 decimals) normalised, up to its sign.
                let q: Vec<f64> = s[3..7].iter().map(|&v| f64::from(v)).collect();
                assert!(
                    (dot(&q, &row.quat).abs() - 1.0).abs() < 3e-4,
                    "episode {e} frame {k}"
                );
                assert_eq!(s[7], row.gripper_m.unwrap() as f32);
                let act = &action[8 * a..8 * a + 8];
                if e == 0 {
                    // A demonstration: the next frame's state.
                    let next = vector(data, "observation.state", (i + 1).min(spans[e].0 + n - 1));
                    assert_eq!(act, &next[8 * a..8 * a + 8]);
                } else {
                    assert_eq!(&act[..3], &row.goal.map(|v| v as f32)[..], "the attractor");
                    assert_eq!(
                        act[7],
                        row.goal_gripper_m.unwrap() as f32,
                        "the commanded gripper"
                    );
                }
                // Sign continuity: each state quaternion in the hemisphere of the previous
                // frame's, the action's in the state's.
                let qa: Vec<f64> = act[3..7].iter().map(|&v| f64::from(v)).collect();
                assert!(dot(&q, &qa) >= 0.0, "episode {e} frame {k}");
                if k > 0 {
                    let prev = vector(data, "observation.state", i - 1);
                    let p: Vec<f64> = prev[8 * a + 3..8 * a + 7]
                        .iter()
                        .map(|&v| f64::from(v))
                        .collect();
                    assert!(dot(&p, &q) >= 0.0, "episode {e} frame {k}: a sign flip");
                }
            }
        }
    }
}

/// tasks.parquet has pandas' index metadata; stats.json and the episodes table's statistics
/// equal values computed here.
#[test]
fn tasks_carry_the_pandas_index_and_stats_are_exact() {
    let f = exported();
    let (out, data, episodes) = (&f.out, &f.data, &f.episodes);
    let total = data.num_rows();
    let length: &Int64Array = col(episodes, "length");
    let ts: &Float32Array = col(data, "timestamp");

    // tasks.parquet: pandas' index metadata in the footer, rows by task_index.
    let (tmeta, tasks) = read(&out.join("meta/tasks.parquet"));
    let kv = tmeta
        .file_metadata()
        .key_value_metadata()
        .expect("key-value metadata");
    let pandas = kv
        .iter()
        .find(|k| k.key == "pandas")
        .expect("the pandas key");
    let pandas: serde_json::Value = serde_json::from_str(pandas.value.as_deref().unwrap()).unwrap();
    assert_eq!(pandas["index_columns"], serde_json::json!(["task"]));
    let ti: &Int64Array = col(&tasks, "task_index");
    assert_eq!(ti.values().to_vec(), vec![0]);
    let tc = tasks
        .column_by_name("task")
        .unwrap()
        .as_any()
        .downcast_ref::<arrow_array::StringArray>()
        .unwrap();
    assert_eq!(tc.value(0), "handover");

    // stats.json against statistics computed here, globally and per episode.
    let stats = json(&out.join("meta/stats.json"));
    let stat_cols = [
        "min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99",
    ];
    for key in ["observation.state", "action", "simple.f_ext_n", "timestamp"] {
        let s = &stats[key];
        for name in stat_cols {
            assert!(s[name].is_array(), "{key} lacks {name}");
        }
        let dims = s["mean"].as_array().unwrap().len();
        for (range, e) in [(0..total, None), (0..length.value(0) as usize, Some(0))] {
            for d in 0..dims {
                let mut x: Vec<f64> = range
                    .clone()
                    .map(|i| {
                        if key == "timestamp" {
                            f64::from(ts.value(i))
                        } else {
                            f64::from(vector(data, key, i)[d])
                        }
                    })
                    .collect();
                x.sort_by(f64::total_cmp);
                let n = x.len() as f64;
                let mean = x.iter().sum::<f64>() / n;
                let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
                let want = [
                    x[0],
                    x[x.len() - 1],
                    mean,
                    std,
                    quantile(&x, 0.01),
                    quantile(&x, 0.5),
                    quantile(&x, 0.99),
                ];
                let got: Vec<f64> = ["min", "max", "mean", "std", "q01", "q50", "q99"]
                    .iter()
                    .map(|name| match e {
                        None => s[name][d].as_f64().unwrap(),
                        Some(e) => {
                            let l: &arrow_array::ListArray =
                                col(episodes, &format!("stats/{key}/{name}"));
                            let v = l.value(e);
                            v.as_any()
                                .downcast_ref::<arrow_array::Float64Array>()
                                .unwrap()
                                .value(d)
                        }
                    })
                    .collect();
                for (w, g) in want.iter().zip(&got) {
                    assert!(
                        (w - g).abs() <= 1e-9 * w.abs().max(1.0),
                        "{key}[{d}] {e:?}: {want:?} vs {got:?}"
                    );
                }
            }
        }
        assert_eq!(s["count"][0], total);
    }
    // The videos' stats are per channel, 3 × 1 × 1, in [0, 1], and ordered.
    for cam in ["front", "top"] {
        let s = &stats[format!("observation.images.{cam}").as_str()];
        assert_eq!(s["count"][0], total);
        for c in 0..3 {
            let v = |name: &str| s[name][c][0][0].as_f64().unwrap();
            assert!(0.0 <= v("min") && v("min") <= v("q01") && v("q01") <= v("q50"));
            assert!(v("q50") <= v("q99") && v("q99") <= v("max") && v("max") <= 1.0);
        }
    }
}

/// One video per episode and camera with exactly one frame per row; meta/simple_bimanual.json
/// names each episode's run, kind and action rule.
#[test]
fn videos_have_one_frame_per_row_and_provenance_names_each_run() {
    let f = exported();
    let (out, episodes) = (&f.out, &f.episodes);
    let length: &Int64Array = col(episodes, "length");

    // Videos: one per episode and camera, exactly one frame per row, from t = 0, H.264
    // yuv420p, a keyframe every 2 frames; the episodes table's time span.
    let to_ts: &arrow_array::Float64Array =
        col(episodes, "videos/observation.images.front/to_timestamp");
    for cam in ["front", "top"] {
        for e in 0..2 {
            let path = out.join(format!(
                "videos/observation.images.{cam}/chunk-000/file-{e:03}.mp4"
            ));
            let (frames, start, codec, pix, keys) = probe(&path);
            assert_eq!(frames as i64, length.value(e), "{}", path.display());
            assert_eq!(
                (start, codec.as_str(), pix.as_str()),
                (0.0, "h264", "yuv420p")
            );
            assert!(
                keys.iter().step_by(2).all(|k| *k),
                "a keyframe every 2 frames"
            );
        }
    }
    assert_eq!(to_ts.value(1), length.value(1) as f64 / f64::from(FPS));

    // Our provenance: each episode's source, kind, action rule and manifest.
    let ours = json(&out.join("meta/simple_bimanual.json"));
    let eps = ours["episodes"].as_array().unwrap();
    assert_eq!(
        (eps[0]["kind"].as_str(), eps[1]["kind"].as_str()),
        (Some("demonstration"), Some("execution"))
    );
    assert_eq!(
        (eps[0]["action"].as_str(), eps[1]["action"].as_str()),
        (Some("next_frame"), Some("attractor"))
    );
    assert_eq!(eps[1]["manifest"]["experiment"], "execute");
}
