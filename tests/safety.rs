//! The safety bounds of every logged run (issue 17): the peaks each run records at every
//! 1 kHz control cycle (`safety.csv`) bound what its logged series show, the commanded torques
//! stay within the Panda's limits and 1 Nm/ms, and `simple check-safety` names a run over a
//! bound (exit 1) and refuses a malformed file (exit 2).

mod common;

use common::{scratch_dir, simple, text};

use std::collections::HashMap;
use std::path::Path;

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
    let dir = scratch_dir("checks");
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

/// A `safety.csv` header and a row within every bound, as the tool writes them.
const HEADER: &str = "trial,run,arm,cycles,pushed_cycles,saturation,spring_force_max_n,\
spring_force_max_t_s,spring_force_axis_max_n,f_max_n,spring_torque_max_nm,\
spring_torque_axis_max_nm,tau_max_nm,coupling_spring_max_n,coupling_f_max_n,\
ee_speed_max_m_per_s,ee_speed_max_t_s,v_max_m_per_s,static_contact_force_n,\
damping_force_max_n,total_force_max_n,total_force_max_t_s,total_force_damping_n,\
torque_ratio_max,torque_demand_ratio_max,torque_clamp_cycles,torque_rate_max_nm_per_ms,\
torque_demand_rate_max_nm_per_ms,rate_clamp_cycles,dt_s";

/// A row within every bound, with some cells replaced (column → text).
fn row(trial: &str, run: &str, set: &[(&str, &str)]) -> String {
    let base = [
        ("trial", trial),
        ("run", run),
        ("arm", "left"),
        ("cycles", "1000"),
        ("pushed_cycles", "0"),
        ("saturation", "norm"),
        ("spring_force_max_n", "30.000000"),
        ("spring_force_max_t_s", "1.0"),
        ("spring_force_axis_max_n", "29"),
        ("f_max_n", "30"),
        ("spring_torque_max_nm", "4.5"),
        ("spring_torque_axis_max_nm", "4"),
        ("tau_max_nm", "4.5"),
        ("coupling_spring_max_n", "0"),
        ("coupling_f_max_n", "0"),
        ("ee_speed_max_m_per_s", "0.654"),
        ("ee_speed_max_t_s", "1.0"),
        ("v_max_m_per_s", "0.6"),
        ("static_contact_force_n", ""),
        ("damping_force_max_n", "12"),
        ("total_force_max_n", "39"),
        ("total_force_max_t_s", "1.0"),
        ("total_force_damping_n", "11"),
        ("torque_ratio_max", "0.9"),
        ("torque_demand_ratio_max", "0.9"),
        ("torque_clamp_cycles", "0"),
        ("torque_rate_max_nm_per_ms", "1.0"),
        ("torque_demand_rate_max_nm_per_ms", "0.5"),
        ("rate_clamp_cycles", "0"),
        ("dt_s", "0.001"),
    ];
    base.iter()
        .map(|(k, v)| set.iter().find(|(c, _)| c == k).map_or(*v, |(_, w)| *w))
        .collect::<Vec<_>>()
        .join(",")
}

fn check(dir: &Path, rows: &[String]) -> (Option<i32>, String) {
    std::fs::create_dir_all(dir.join("study")).unwrap();
    std::fs::write(
        dir.join("study/safety.csv"),
        format!("{HEADER}\n{}\n", rows.join("\n")),
    )
    .unwrap();
    let o = simple().arg("check-safety").arg(dir).output().unwrap();
    (o.status.code(), text(&o))
}

#[test]
fn check_safety_names_the_run_over_a_bound_and_refuses_malformed_input() {
    let dir = scratch_dir("check");
    // 1.09 v_max, the spring at F_max and τ_max, a 39 N total force of which 11 N damping
    // (the total is reported, not bounded), a static press at 1.09 F_max: within.
    let (code, said) = check(
        &dir.join("ok"),
        &[
            row("0", "execution_0", &[]),
            row("", "force_wall", &[("static_contact_force_n", "32.7")]),
        ],
    );
    assert_eq!(code, Some(0), "{said}");
    assert!(said.contains("every run within every bound"), "{said}");
    assert!(
        said.contains("total force |KΔx − Dẋ| up to 39.00 N (11.00 N of it damping"),
        "{said}"
    );

    // One bound over at a time: exit 1, naming the run and the bound.
    let cases: [(&[(&str, &str)], &str); 8] = [
        (
            &[("ee_speed_max_m_per_s", "0.72")],
            "end-effector speed 0.7200 m/s over its bound 0.6600",
        ),
        (
            &[("spring_force_max_n", "30.1")],
            "spring force 30.1000 N over its bound 30.0000",
        ),
        // Per axis (the authors' clamp): the norm may exceed F_max, a component may not.
        (
            &[
                ("saturation", "per_axis"),
                ("spring_force_axis_max_n", "30.5"),
            ],
            "spring force 30.5000 N",
        ),
        (
            &[("spring_torque_max_nm", "4.6")],
            "spring torque 4.6000 Nm",
        ),
        (
            &[("coupling_spring_max_n", "41"), ("coupling_f_max_n", "40")],
            "coupling spring 41.0000 N",
        ),
        (
            &[("static_contact_force_n", "33.3")],
            "static contact force 33.3000 N",
        ),
        (&[("torque_ratio_max", "1.02")], "joint torque sent 1.0200"),
        (
            &[("torque_rate_max_nm_per_ms", "1.01")],
            "torque rate sent 1.0100 Nm/ms",
        ),
    ];
    for (k, (set, named)) in cases.iter().enumerate() {
        let (code, said) = check(
            &dir.join(format!("over{k}")),
            &[row("0", "execution_0", &[]), row("3", "correction_2", set)],
        );
        assert_eq!(code, Some(1), "{set:?}: {said}");
        assert!(
            said.contains(&format!("trial 3 correction_2/left: {named}")),
            "{set:?}: {said}"
        );
        assert!(said.contains("1 runs over a safety bound"), "{said}");
    }
    // The per-axis row's norm above F_max alone is within its bound.
    let (code, said) = check(
        &dir.join("axis"),
        &[row(
            "0",
            "x",
            &[
                ("saturation", "per_axis"),
                ("spring_force_max_n", "51.9"),
                ("spring_force_axis_max_n", "30"),
            ],
        )],
    );
    assert_eq!(code, Some(0), "{said}");
    // A demand over the limits that the clamp and the rate limiter met: a warning with the
    // counts, not a failure.
    let (code, said) = check(
        &dir.join("clamped"),
        &[row(
            "1",
            "execution_2",
            &[
                ("torque_demand_ratio_max", "1.4"),
                ("torque_clamp_cycles", "37"),
                ("rate_clamp_cycles", "5"),
                ("torque_demand_rate_max_nm_per_ms", "3.2"),
            ],
        )],
    );
    assert_eq!(code, Some(0), "{said}");
    assert!(
        said.contains(
            "the torque clamp acted in 1 runs (37 cycles), the rate limiter in 1 runs (5 cycles)"
        ),
        "{said}"
    );
    assert!(
        said.contains("trial 1 execution_2/left: clamp 37 cycles (demand up to 1.400 τ_max)"),
        "{said}"
    );

    // A cell that is not a number, an unknown saturation, an old file without the spring
    // columns, or no file at all: bad input.
    for (k, bad) in [
        format!(
            "{HEADER}\n{}",
            row("0", "x", &[("ee_speed_max_m_per_s", "fast")])
        ),
        format!("{HEADER}\n{}", row("0", "x", &[("saturation", "tanh")])),
        "trial,run,arm,torque_ratio_max\n0,x,left,0.5".to_owned(),
    ]
    .iter()
    .enumerate()
    {
        let d = dir.join(format!("bad{k}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("safety.csv"), bad).unwrap();
        let o = simple().arg("check-safety").arg(&d).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains("safety.csv"), "{}", text(&o));
    }
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = simple().arg("check-safety").arg(&empty).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed results are the default run's: every run of every study within every bound
/// the paper and the Panda set (issue: the check used to exit 1 on them).
#[test]
fn the_committed_results_are_within_every_safety_bound() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let o = simple().arg("check-safety").arg(&results).output().unwrap();
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    // Every study of the default run wrote its safety.csv.
    let files: usize = said
        .lines()
        .next()
        .and_then(|l| l.split(" in ").nth(1))
        .and_then(|l| l.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    // controller_checks, crate_async, crate_sync, handover, user_teleop, user_corrections.
    assert!(files >= 6, "{said}");
}
