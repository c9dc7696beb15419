//! Preemption of `simple reproduce`: on SIGTERM (what Slurm's scancel, requeue and preemption
//! send, SIGKILL following after KillWait) a run stops at once, keeps every finished fragment,
//! leaves no temporary file, exits 130, and `--resume` then ends with the bytes of an
//! uninterrupted run.

mod common;

use common::{scratch, simple};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Every file below `dir`, relative path → bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        // (Before the run has made the folder, there is nothing yet.)
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Ok(bytes) = std::fs::read(&p) {
                // (While the run goes on, a temporary file may be renamed before it is read.)
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.push((rel, bytes));
            }
        }
    }
    out.sort();
    out
}

/// The fragments written so far: every `.units/<experiment>/<unit>.json` (not plan.json, not
/// the temporary `.<unit>.json.tmp-<pid>` of a write in progress).
fn fragments(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files(dir)
        .into_iter()
        .filter(|(n, _)| {
            let parts: Vec<&str> = n.split('/').collect();
            parts.len() == 3
                && parts[0] == ".units"
                && !parts[2].starts_with('.')
                && parts[2].ends_with(".json")
        })
        .collect()
}

/// Shard 1 of 4 of the quick plan: one dual-arm trial (crate_sync, about 25 s on one worker)
/// beside a controller check, the vector fields and a chunk of 20 rollouts that the second
/// worker finishes in a second or two. So fragments exist long before the run ends, and the
/// test stays short. The output of a shard is its fragments, compared byte for byte below.
const RUN: [&str; 6] = ["reproduce", "--quick", "--jobs", "2", "--shard", "1/4"];

#[test]
fn sigterm_stops_at_once_keeps_fragments_and_resumes_to_the_same_bytes() {
    let (whole, cut) = (scratch("whole"), scratch("cut"));
    // The uninterrupted run, meanwhile.
    let mut reference = simple()
        .args(RUN)
        .arg("--out")
        .arg(&whole)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut child = simple()
        .args(RUN)
        .arg("--out")
        .arg(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let before = loop {
        let f = fragments(&cut);
        if f.len() >= 3 {
            break f;
        }
        assert!(Instant::now() < deadline, "no fragments after 120 s");
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the signal"
    );

    // SIGTERM through kill(1): the tests, like the crate, use no unsafe.
    let sent = Instant::now();
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    // A behavioural bound: the handler waits only for the fragment writes in flight (a few ms),
    // so the process is gone well within the second Slurm's KillWait leaves at the least.
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            sent.elapsed() < Duration::from_secs(5),
            "still running 5 s after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(1));
    };
    let took = sent.elapsed();
    eprintln!(
        "exited {:?} {:.1} ms after SIGTERM, {} fragments",
        status.code(),
        took.as_secs_f64() * 1e3,
        before.len()
    );
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("rerun with --resume"), "{stderr}");

    // Every fragment seen before the signal is still there, unchanged; every fragment is whole
    // JSON; no temporary file is left.
    let after = fragments(&cut);
    for f in &before {
        assert!(after.contains(f), "{} lost or changed", f.0);
    }
    for (name, bytes) in &after {
        assert!(
            serde_json::from_slice::<serde_json::Value>(bytes).is_ok(),
            "{name} is not JSON"
        );
    }
    let all = files(&cut);
    assert!(
        all.iter().all(|(n, _)| !n.contains(".tmp-")),
        "temporary files left: {:?}",
        all.iter()
            .filter(|(n, _)| n.contains(".tmp-"))
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
    );

    let resumed = simple()
        .args(RUN)
        .arg("--resume")
        .arg("--out")
        .arg(&cut)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&resumed.stdout);
    assert_eq!(
        resumed.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    // It ran only what was missing, and something was (the unit in progress at the signal).
    let ran: usize = stdout
        .strip_prefix("ran ")
        .and_then(|s| s.split_once(' '))
        .and_then(|(n, _)| n.parse().ok())
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(ran >= 1, "{stdout}");
    assert!(
        stdout.contains(&format!("({} already done)", after.len())),
        "{stdout}"
    );
    assert_eq!(reference.wait().unwrap().code(), Some(0));

    // The same bytes, fragments and plan included; run.log holds the timings.
    let strip = |v: Vec<(String, Vec<u8>)>| -> Vec<(String, Vec<u8>)> {
        v.into_iter().filter(|(n, _)| n != "run.log").collect()
    };
    let (x, y) = (strip(files(&whole)), strip(files(&cut)));
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y));
    assert!(x.len() >= 5, "only {} files", x.len());
    for ((n, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{n} differs");
    }
    for d in [whole, cut] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
