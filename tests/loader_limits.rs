//! Regression tests for the loader bugs found while fuzzing (`tests/fuzz_loaders.rs`), one per
//! bug and named after it, and the size caps every loader applies: each input below made a
//! loader panic, abort, allocate gigabytes, read forever or exit with the wrong code before
//! the fix; each must now be refused as bad input, quickly.

mod common;

use std::path::Path;
use std::time::Instant;

use common::fuzz::{self, zip_entries, zip_of, Npy, Verdict};
use simple_bimanual::mujoco::{mjcf_limits, MjError, Model};
use simple_bimanual::policy::demo::MAX_SAMPLES;
use simple_bimanual::{policy::Recording, robot::Side};

/// The single-arm fixture with array `name` changed by `change`.
fn npz_with(name: &str, change: impl FnOnce(&mut Npy)) -> Vec<u8> {
    let bytes = std::fs::read(common::recordings_dir().join("panda_right_last.npz")).unwrap();
    let mut entries = zip_entries(&bytes).unwrap();
    let entry = entries
        .iter_mut()
        .find(|(n, _)| n == &format!("{name}.npy"))
        .unwrap();
    let mut npy = Npy::parse(&entry.1).unwrap();
    change(&mut npy);
    entry.1 = npy.bytes();
    zip_of(&entries)
}

/// Runs the `.npz` loader on `bytes` through the harness (no panic, no hang, bad input) and
/// returns its message; also the peak heap the load took where allocations are counted.
fn refused_npz(test: &str, bytes: &[u8]) -> String {
    let dir = fuzz::scratch(test);
    let loader = fuzz::loader("recording-npz");
    let message = fuzz::assert_refused(&loader, &dir, bytes);
    {
        let path = dir.join(loader.file_name);
        let info = allocation_counter::measure(|| {
            let _ = Recording::read_npz(&path, 30.0, Side::Right);
        });
        assert!(
            info.bytes_max < 16 << 20,
            "{test}: the refused load allocated {} bytes at its peak",
            info.bytes_max
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    message
}

/// Bug: a shape whose product wraps around u64 (4 × 2^62 = 2^64 → 0 values) made npyz read
/// nothing, and the loader then asked for a `Vec` of 2^62 samples: "capacity overflow" panic.
#[test]
fn npz_shape_whose_product_wraps_to_zero_panicked_with_capacity_overflow() {
    let bytes = npz_with("recorded_ori", |n| n.shape = vec![4, 1 << 62]);
    let e = refused_npz("wrap", &bytes);
    assert!(e.contains("recorded_ori") && e.contains("more than"), "{e}");
}

/// Bug: a format-2.0 header declaring 4 GiB made npyz allocate 4 GiB for the header text
/// before reading it (an abort where memory is limited).
#[test]
fn npz_header_length_of_4_gib_was_allocated_before_reading() {
    let bytes = npz_with("recorded_traj", |n| {
        n.version = (2, 0);
        n.header_length = Some(u32::MAX);
    });
    let e = refused_npz("header-length", &bytes);
    assert!(e.contains("4294967295 bytes"), "{e}");
}

/// Bug: a header's sample count was trusted. A deflated `.npz` of 1 MB claiming (3, 3 600 001)
/// zeros (86 MB of data; zeros compress 1000:1) was read whole, and the loader held twice
/// that before it found the other arrays shorter. Now the header is refused before any data
/// is read (peak heap under 16 MiB where allocations are counted); a claimed billion too.
#[test]
fn npz_claiming_more_than_the_sample_cap_was_read_whole() {
    let n = MAX_SAMPLES as u64 + 1;
    let bytes = npz_with("recorded_traj", |npy| {
        npy.shape = vec![3, n];
        npy.data = vec![0u8; 3 * n as usize * 8];
    });
    let entries = zip_entries(&bytes).unwrap();
    let bomb = fuzz::zip_deflated(&entries);
    assert!(
        bomb.len() < 1 << 20,
        "the test file has {} bytes",
        bomb.len()
    );
    let e = refused_npz("bomb", &bomb);
    assert!(
        e.contains(&format!("{n} samples, more than {MAX_SAMPLES}")),
        "{e}"
    );
    let bytes = npz_with("recorded_traj", |npy| npy.shape = vec![3, 1_000_000_000]);
    let e = refused_npz("billion", &bytes);
    assert!(e.contains("1000000000 samples"), "{e}");
}

/// A file of up to 64 MiB is read whole before zip searches it (zip seeks backwards a few
/// bytes at a time, and a file that is not a zip took ~65 000 reads and seeks, 19 ms of system
/// time each in the fuzz test); a larger one is read as a stream. Both give the same
/// recording: the two-arm fixture, and the same entries with 65 MiB of padding beside them.
#[test]
fn an_npz_over_64_mib_is_read_as_a_stream_and_gives_the_same_recording() {
    let dir = fuzz::scratch("large-npz");
    std::fs::create_dir_all(&dir).unwrap();
    let fixture = common::recordings_dir().join("dual_last.npz");
    let small = Recording::read_npz(&fixture, 30.0, Side::Right).unwrap();
    let mut entries = zip_entries(&std::fs::read(&fixture).unwrap()).unwrap();
    entries.push(("padding.bin".to_owned(), vec![0u8; 65 << 20]));
    let large = dir.join("large.npz");
    std::fs::write(&large, zip_of(&entries)).unwrap();
    assert!(std::fs::metadata(&large).unwrap().len() > 64 << 20);
    assert_eq!(
        Recording::read_npz(&large, 30.0, Side::Right).unwrap(),
        small
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Unchanged: dtypes other than the four the authors' files use are refused by name.
#[test]
fn npz_with_an_unknown_dtype_is_refused_naming_it() {
    let bytes = npz_with("recorded_gripper", |n| n.descr = "'<c16'".to_owned());
    let e = refused_npz("dtype", &bytes);
    assert!(e.contains("<c16") && e.contains("<f8"), "{e}");
}

/// Bug: every text loader read `/dev/zero` forever (Recording::read_csv read it into one
/// string, the others into one CSV record) until memory ran out. Now the 64 KiB line cap
/// stops each after one line.
#[test]
fn csv_loaders_read_dev_zero_forever() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    for name in [
        "demo-csv",
        "letters-demo-or-b",
        "recording-csv",
        "recording-read-csv",
        "waypoints-csv",
    ] {
        let loader = fuzz::loader(name);
        let start = Instant::now();
        match fuzz::run_path(&loader, Path::new("/dev/zero")) {
            Ok(Verdict::Refused(e)) => assert!(e.contains("longer than 65536 bytes"), "{e}"),
            other => panic!("{name}: {other:?}"),
        }
        // The hang check's bound, not a timing: one 64 KiB line is read.
        assert!(start.elapsed() < fuzz::DEADLINE);
    }
}

/// The row cap: a CSV one sample past [`MAX_SAMPLES`] is refused at that row (read, not
/// kept: memory stays at one record).
#[test]
fn demo_csv_one_sample_past_the_cap_is_refused() {
    let dir = fuzz::scratch("rows");
    let path = dir.join("long.csv");
    let mut text = String::from("t,x,y\n");
    for i in 0..=MAX_SAMPLES {
        text.push_str(&format!("{i},0,0\n"));
    }
    std::fs::write(&path, text).unwrap();
    let loader = fuzz::loader("demo-csv");
    match fuzz::run_path(&loader, &path) {
        Ok(Verdict::Refused(e)) => {
            assert!(
                e.contains(&format!("more than {} lines", MAX_SAMPLES + 1)),
                "{e}"
            )
        }
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn refused_model(xml: &str) -> String {
    let start = Instant::now();
    let e = match Model::from_xml_str(xml) {
        Err(e @ MjError::Refused { .. }) => e.to_string(),
        Err(other) => panic!("not refused by the MJCF scan: {other}"),
        Ok(_) => panic!("loaded"),
    };
    // Refused by the scan, before MuJoCo compiles anything, within the hang check's bound
    // (before the fix these inputs took 10 s to over a minute, or aborted).
    assert!(start.elapsed() < fuzz::DEADLINE, "{e}");
    e
}

/// Bug: `<size nkey="100000000">` made MuJoCo's compiler allocate keyframes for 10^8 states;
/// under a 4 GB memory limit its `std::bad_alloc` aborted the process ("Rust cannot catch
/// foreign exceptions").
#[test]
fn mjcf_size_nkey_1e8_aborted_the_process() {
    let e = refused_model(
        r#"<mujoco><size nkey="100000000"/><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>"#,
    );
    assert!(e.contains("nkey") && e.contains("more than 1000"), "{e}");
}

/// Bug: a 200-byte composite of 2000 × 2000 bodies compiled for over a minute using 23 GB.
#[test]
fn mjcf_composite_of_four_million_bodies_took_23_gb() {
    let e = refused_model(
        r#"<mujoco><worldbody><body pos="0 0 1"><freejoint/><composite type="grid" count="2000 2000 1" spacing="0.01"><geom size="0.001"/></composite></body></worldbody></mujoco>"#,
    );
    assert!(e.contains("<composite>") && e.contains("bodies"), "{e}");
}

/// Bug: a 10^5 × 10^5 height field took 24 s and 5.5 GB before MuJoCo gave up.
#[test]
fn mjcf_hfield_of_1e10_samples_took_24_s() {
    let e = refused_model(
        r#"<mujoco><asset><hfield name="h" nrow="100000" ncol="100000" size="1 1 1 1"/></asset><worldbody><geom type="hfield" hfield="h"/></worldbody></mujoco>"#,
    );
    assert!(e.contains("samples"), "{e}");
}

/// Bug: 5 000 free bodies (a 290 kB file) took 10 s to compile (the cost grows with the
/// square of the degrees of freedom); the cap is 1000 bodies and 3000 degrees of freedom.
#[test]
fn mjcf_five_thousand_free_bodies_took_10_s() {
    let bodies: String = (0..5000)
        .map(|i| format!("<body pos=\"{i} 0 0\"><freejoint/><geom size=\"0.1\"/></body>"))
        .collect();
    let e = refused_model(&format!("<mujoco><worldbody>{bodies}</worldbody></mujoco>"));
    assert!(e.contains("more than"), "{e}");
    // At the caps a model still loads, in well under the deadline.
    let bodies: String = (0..500)
        .map(|i| format!("<body pos=\"{i} 0 0\"><freejoint/><geom size=\"0.1\"/></body>"))
        .collect();
    let model =
        Model::from_xml_str(&format!("<mujoco><worldbody>{bodies}</worldbody></mujoco>")).unwrap();
    assert_eq!(model.nv() as u64, mjcf_limits::MAX_DOFS);
}

/// The caps also hold through `<include>`: an included file is scanned like the model.
#[test]
fn mjcf_include_is_scanned_too() {
    let dir = fuzz::scratch("include");
    std::fs::write(
        dir.join("part.xml"),
        r#"<mujoco><size njmax="2000000000"/></mujoco>"#,
    )
    .unwrap();
    let main = dir.join("main.xml");
    std::fs::write(
        &main,
        r#"<mujoco><include file="part.xml"/><worldbody><geom size="0.1"/></worldbody></mujoco>"#,
    )
    .unwrap();
    let e = Model::from_xml_file(&main).unwrap_err().to_string();
    assert!(e.contains("part.xml") && e.contains("njmax"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Our scenes are far below every cap.
#[test]
fn the_committed_scenes_load_under_the_caps() {
    for m in ["dual_panda", "crate", "crate_high", "handover"] {
        let model = Model::from_xml_file(common::repo_path(&format!("models/{m}.xml"))).unwrap();
        assert!((model.nbody() as u64) < mjcf_limits::MAX_BODIES / 10, "{m}");
        assert!((model.nv() as u64) < mjcf_limits::MAX_DOFS / 10, "{m}");
        assert!((model.ngeom() as u64) < mjcf_limits::MAX_GEOMS / 10, "{m}");
    }
}

/// Bug: `Model::from_xml_str("")` panicked: MuJoCo's `mj_makeEmptyFileVFS` raises mju_error
/// for a file of size 0, and that unwound outside the wrapper's guard (found by the fuzz
/// suite's first arbitrary input, the empty one).
#[test]
fn mjcf_string_that_is_empty_panicked() {
    let loader = fuzz::loader("mjcf-string");
    let dir = fuzz::scratch("empty-xml");
    let e = fuzz::assert_refused(&loader, &dir, b"");
    assert!(e.contains("empty"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    // An empty file goes through MuJoCo's own reader, which reports it.
    let dir = fuzz::scratch("empty-file");
    let e = fuzz::assert_refused(&fuzz::loader("mjcf-file"), &dir, b"");
    assert!(e.to_lowercase().contains("empty"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bug: a scene path that is not UTF-8 was reported as a failure of the tool (exit code 1);
/// it is the user's input (exit code 2).
#[test]
fn scene_path_that_is_not_utf8_exited_1() {
    use std::os::unix::ffi::OsStrExt;
    let dir = fuzz::scratch("path");
    let path = dir.join(std::ffi::OsStr::from_bytes(b"scene-\xff.xml"));
    std::fs::write(&path, common::PENDULUM_AND_BOX).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_simple"))
        .args(["model", "check"])
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("not valid UTF-8"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
