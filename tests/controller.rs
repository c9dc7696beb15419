//! The controller checks (paper §IV-C to §IV-E), asserted: each runs the real dual-Panda scene in MuJoCo.

use simple_bimanual::experiment::config::DampingChoice;
use simple_bimanual::experiment::controller_checks::{
    self, checks, BoundKind, CheckParams, CheckRun,
};

/// The measured value of row `name`, and its bound's kind.
fn measured(runs: &[CheckRun], name: &str) -> (f64, BoundKind) {
    let row = runs
        .iter()
        .flat_map(|r| &r.rows)
        .find(|r| r.name == name)
        .unwrap_or_else(|| panic!("no row {name}"));
    (row.measured, row.kind)
}

/// No control step of any run exceeded a joint torque or torque-rate limit (they are counted
/// over every step of every check).
fn assert_within_limits(runs: &[CheckRun]) {
    for run in runs {
        assert!(run.steps > 0);
        assert_eq!(run.torque_violations, 0, "{}: torque limit", run.name);
        assert_eq!(run.rate_violations, 0, "{}: torque-rate limit", run.name);
    }
}

/// `name` measured within [lo, hi] (in its unit), and its summary row states the same side.
fn assert_in(runs: &[CheckRun], name: &str, lo: f64, hi: f64) {
    let (v, kind) = measured(runs, name);
    assert!(v >= lo && v <= hi, "{name}: {v} outside [{lo}, {hi}]");
    let expected = if hi.is_finite() {
        BoundKind::AtMost
    } else {
        BoundKind::AtLeast
    };
    assert_eq!(kind, expected, "{name}: summary.csv states the other side");
}

#[test]
fn speed_stays_within_the_saturation_bounds() {
    let p = CheckParams::default();
    let runs = checks::speed(&p).unwrap();
    // Eq. 9: the saturation bounds the free-motion speed by v_max; the peak must also come
    // close to it (else the bound is not what limits the motion).
    let v = p.impedance().limits.linear.v_max;
    assert_in(&runs, "speed_linear_peak_max", 0.0, 1.1 * v);
    assert_in(&runs, "speed_linear_peak_min", 0.5 * v, f64::INFINITY);
    assert_in(&runs, "speed_linear_final_error", 0.0, 0.005);
    // Past the goal by less than the saturated displacement Δx_max (paper §V: 5 cm).
    assert_in(&runs, "speed_linear_overshoot", 0.0, 0.05);
    let w = p.impedance().limits.angular.v_max;
    assert_in(&runs, "speed_angular_peak_max", 0.0, 1.1 * w);
    assert_in(&runs, "speed_angular_peak_min", 0.5 * w, f64::INFINITY);
    assert_in(&runs, "speed_angular_final_error", 0.0, 0.02);
    assert_within_limits(&runs);
}

#[test]
fn wall_force_stays_below_f_max() {
    let p = CheckParams::default();
    let runs = [checks::force(&p).unwrap()];
    // Eq. 14: the steady push on a rigid wall is bounded by F_max (10 % for contact noise),
    // and it is a real push (at least half of F_max with the goal 0.3 m behind the wall).
    let f = p.impedance().limits.linear.f_max;
    assert_in(&runs, "force_wall_steady", 0.0, 1.1 * f);
    assert_in(&runs, "force_wall_contact", 0.5 * f, f64::INFINITY);
    assert_within_limits(&runs);
}

#[test]
fn teaching_mode_is_free_and_still() {
    let p = CheckParams::default();
    let runs = [checks::teach(&p).unwrap()];
    // Gravity compensated: it drifts less than 1 mm/s alone, and a 10 N push for 0.3 s moves
    // it at least 1 cm (a free 3–4 kg effective mass would move ≈ F t² / 2m ≈ 10 cm).
    assert_in(&runs, "teach_still_drift", 0.0, 0.001);
    assert_in(&runs, "teach_push_moves", 0.01, f64::INFINITY);
    assert_within_limits(&runs);
}

#[test]
fn stiffness_regulation_follows_eq_15() {
    let p = CheckParams::default();
    let runs = checks::regulation(&p).unwrap();
    // The arm yields F / (β K̂) with β from σ by eq. 15, within 15 % (joint friction of
    // 0.15–0.65 Nm resists part of a 12 N push), and at σ = 1 it is free.
    assert_in(
        &runs,
        "regulation_threshold_compliance_relative_error",
        0.0,
        0.15,
    );
    assert_in(
        &runs,
        "regulation_half_compliance_relative_error",
        0.0,
        0.15,
    );
    assert_in(
        &runs,
        "regulation_sigma_one_push_moves",
        0.01,
        f64::INFINITY,
    );
    assert_within_limits(&runs);
}

#[test]
fn coupling_makes_the_other_arm_follow() {
    let p = CheckParams::default();
    let runs = checks::coupling(&p).unwrap();
    // Eq. 16–17: with K_c the right arm keeps the relative pose within 1 cm while the left
    // one is dragged 5 cm; without it, it stays within 5 mm.
    let push = p.coupling_push_m;
    assert_in(
        &runs,
        "coupling_on_leader_pushed",
        0.9 * push,
        f64::INFINITY,
    );
    assert_in(&runs, "coupling_on_relative_error", 0.0, 0.01);
    assert_in(
        &runs,
        "coupling_off_leader_pushed",
        0.9 * push,
        f64::INFINITY,
    );
    assert_in(&runs, "coupling_off_follower_moved", 0.0, 0.005);
    assert_within_limits(&runs);
}

#[test]
fn inertia_aware_damping_respects_the_speed_bound_and_damps_the_overshoot() {
    // With D from Λ, eq. 9 in its general form K⁻¹ D v_max still bounds the speed.
    let mut params = CheckParams::default();
    params.controller.damping = DampingChoice::InertiaAware;
    params.controller.damping_ratio = 1.0;
    let runs = checks::speed(&params).unwrap();
    let v = params.impedance().limits.linear.v_max;
    let w = params.impedance().limits.angular.v_max;
    assert_in(&runs, "speed_linear_peak_max", 0.0, 1.1 * v);
    assert_in(&runs, "speed_angular_peak_max", 0.0, 1.1 * w);
    assert_within_limits(&runs);
    let overshoot = |runs: &[CheckRun]| {
        runs[0]
            .rows
            .iter()
            .find(|r| r.name == "speed_linear_overshoot")
            .unwrap()
            .measured
    };
    let paper = overshoot(&checks::speed(&CheckParams::default()).unwrap());
    let aware = overshoot(&runs);
    eprintln!("overshoot: paper {paper} m, inertia-aware {aware} m");
    assert!(
        aware <= paper + 1e-6,
        "inertia-aware {aware} m vs paper {paper} m"
    );
    assert!(aware < 0.002, "critically damped: overshoot {aware} m");
}

#[test]
fn two_runs_write_identical_bytes() {
    let base = std::env::temp_dir().join(format!("simple-checks-{}", std::process::id()));
    let dirs = [base.join("a"), base.join("b")];
    for d in &dirs {
        let params = CheckParams::default();
        std::fs::create_dir_all(d).unwrap();
        let runs = controller_checks::run_all(&params).unwrap();
        controller_checks::write_runs(d, &params, &runs).unwrap();
    }
    let mut names: Vec<_> = std::fs::read_dir(&dirs[0])
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.len() >= 9, "{names:?}");
    for name in &names {
        let a = std::fs::read(dirs[0].join(name)).unwrap();
        let b = std::fs::read(dirs[1].join(name)).unwrap();
        assert!(a == b, "{name:?} differs between two identical runs");
    }
    // No temporary file is left behind by the atomic writes.
    assert!(names.iter().all(|n| !n.to_string_lossy().starts_with('.')));
    std::fs::remove_dir_all(&base).unwrap();
}
