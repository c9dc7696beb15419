//! The safety bounds of every logged run (issue 17): the peaks each run records at every
//! 1 kHz control cycle (`safety.csv`) bound what its logged series show, the commanded torques
//! stay within the Panda's limits and 1 Nm/ms, and `simple check-safety` names a run over a
//! bound (exit 1) and refuses a malformed file (exit 2).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn simple() -> Command {
    Command::new(env!("CARGO_BIN_EXE_simple"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("simple-safety-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A CSV as rows of column → cell.
fn table(path: &Path) -> Vec<HashMap<String, String>> {
    let body = std::fs::read_to_string(path).unwrap();
    let mut lines = body.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?}", row[key]))
}

#[test]
fn the_peaks_of_every_cycle_bound_the_logged_series_and_the_torques_stay_within_the_limits() {
    let dir = temp("checks");
    let out = dir.join("cc");
    let o = simple()
        .args(["run", "controller_checks", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let safety = table(&out.join("safety.csv"));
    assert!(!safety.is_empty());
    let mut compared = 0;
    for row in &safety {
        // The commanded torque is clamped, then rate limited from the last one: within the
        // Panda's limits and 1 Nm per 1 ms cycle at every cycle (1e-6 for the 6 decimals).
        assert!(num(row, "torque_ratio_max") <= 1.0 + 1e-6, "{row:?}");
        assert!(
            num(row, "torque_rate_max_nm_per_ms") <= 1.0 + 1e-6,
            "{row:?}"
        );
        assert_eq!(num(row, "dt_s"), 0.001);
        let series = out.join(format!("{}.csv", row["run"]));
        if !series.is_file() || row["pushed_cycles"] != "0" {
            continue;
        }
        // Every logged sample is one of the cycles the peaks saw (no push excluded here), so
        // the logged maxima cannot exceed them: speed directly, and the largest torque of any
        // joint at most the peak fraction of the largest limit (87 Nm).
        let mine: Vec<_> = table(&series)
            .into_iter()
            .filter(|r| r["arm"] == row["arm"])
            .collect();
        assert!(!mine.is_empty());
        let logged_speed = mine
            .iter()
            .map(|r| num(r, "speed_m_per_s"))
            .fold(0.0, f64::max);
        let logged_tau = mine
            .iter()
            .map(|r| num(r, "max_abs_tau_nm"))
            .fold(0.0, f64::max);
        assert!(
            logged_speed <= num(row, "ee_speed_max_m_per_s") + 2e-6,
            "{}: logged {logged_speed} m/s above the peak {row:?}",
            row["run"]
        );
        assert!(
            logged_tau <= 87.0 * num(row, "torque_ratio_max") + 1e-4,
            "{}: logged {logged_tau} Nm above the peak {row:?}",
            row["run"]
        );
        compared += 1;
    }
    assert!(compared >= 4, "compared {compared} runs with their series");
    // The linear speed check moves the right arm 0.4 m: its peak is a real speed, and the
    // controller's saturation keeps it under v_max (eq. 9).
    let step = safety
        .iter()
        .find(|r| r["run"] == "speed_linear" && r["arm"] == "right")
        .unwrap();
    let (v, v_max) = (
        num(step, "ee_speed_max_m_per_s"),
        num(step, "v_max_m_per_s"),
    );
    assert!(v > 0.2 && v <= v_max * 1.1, "peak {v} m/s, v_max {v_max}");
    let o = simple().arg("check-safety").arg(&out).output().unwrap();
    let said = text(&o);
    assert!(
        o.status.success(),
        "every controller check within every bound: {said}"
    );
    assert!(said.contains("in 1 safety.csv files"), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

const HEADER: &str = "trial,run,arm,cycles,pushed_cycles,torque_ratio_max,torque_rate_max_nm_per_ms,ee_speed_max_m_per_s,ee_speed_max_t_s,v_max_m_per_s,policy_force_max_n,policy_force_max_t_s,f_max_n,dt_s";

#[test]
fn check_safety_names_the_run_over_a_bound_and_refuses_malformed_input() {
    let dir = temp("check");
    let ok = dir.join("ok");
    std::fs::create_dir_all(ok.join("study")).unwrap();
    // 1.09 v_max and 1.09 F_max: within the 1.1.
    std::fs::write(
        ok.join("study/safety.csv"),
        format!("{HEADER}\n0,execution_0,left,1000,0,0.9,1.0,0.654,1.0,0.6,32.7,1.0,30,0.001\n"),
    )
    .unwrap();
    let o = simple().arg("check-safety").arg(&ok).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("every run within every bound"));

    // One row at 1.2 v_max: exit 1, and the run is named with its value.
    let over = dir.join("over");
    std::fs::create_dir_all(over.join("study")).unwrap();
    std::fs::write(
        over.join("study/safety.csv"),
        format!(
            "{HEADER}\n0,execution_0,left,1000,0,0.9,1.0,0.6,1.0,0.6,30,1.0,30,0.001\n\
             3,correction_2,right,1000,10,0.9,1.0,0.72,1.0,0.6,30,1.0,30,0.001\n"
        ),
    )
    .unwrap();
    let o = simple().arg("check-safety").arg(&over).output().unwrap();
    let said = text(&o);
    assert_eq!(o.status.code(), Some(1), "{said}");
    assert!(
        said.contains("trial 3 correction_2/right: speed 0.7200 m/s = 1.200 v_max"),
        "{said}"
    );
    assert!(said.contains("1 runs over a safety bound"), "{said}");

    // A torque rate of 1.01 Nm/ms is over its bound of 1 (no 10 % margin there).
    std::fs::write(
        over.join("study/safety.csv"),
        format!("{HEADER}\n,speed,left,1000,0,0.9,1.01,0.6,1.0,0.6,30,1.0,30,0.001\n"),
    )
    .unwrap();
    let o = simple().arg("check-safety").arg(&over).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));

    // A cell that is not a number, or no file at all: bad input.
    let bad = dir.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(
        bad.join("safety.csv"),
        format!("{HEADER}\n0,x,left,1,0,fast,1,1,1,1,1,1,1,0.001\n"),
    )
    .unwrap();
    let o = simple().arg("check-safety").arg(&bad).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("safety.csv"), "{}", text(&o));
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = simple().arg("check-safety").arg(&empty).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
