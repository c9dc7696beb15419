//! The controller checks (paper §IV-C to §IV-E), asserted: each runs the real dual-Panda scene in MuJoCo.

use simple_bimanual::control::DampingDesign;
use simple_bimanual::experiment::controller_checks::{self, checks, CheckParams, CheckRun};

fn assert_passes(runs: &[CheckRun]) {
    for run in runs {
        assert!(!run.rows.is_empty());
        for row in &run.rows {
            assert!(
                row.pass,
                "{}: measured {} {}, bound {}",
                row.name, row.measured, row.unit, row.bound
            );
        }
        // Limits are counted over every control step of every check.
        assert!(run.steps > 0);
        assert_eq!(
            run.torque_violations, 0,
            "{}: torque limit exceeded",
            run.name
        );
        assert_eq!(
            run.rate_violations, 0,
            "{}: torque-rate limit exceeded",
            run.name
        );
    }
}

#[test]
fn speed_stays_within_the_saturation_bounds() {
    assert_passes(&checks::speed(&CheckParams::default()).unwrap());
}

#[test]
fn wall_force_stays_below_f_max() {
    assert_passes(&[checks::force(&CheckParams::default()).unwrap()]);
}

#[test]
fn teaching_mode_is_free_and_still() {
    assert_passes(&[checks::teach(&CheckParams::default()).unwrap()]);
}

#[test]
fn stiffness_regulation_follows_eq_15() {
    assert_passes(&[checks::regulation(&CheckParams::default()).unwrap()]);
}

#[test]
fn coupling_makes_the_other_arm_follow() {
    assert_passes(&checks::coupling(&CheckParams::default()).unwrap());
}

#[test]
fn inertia_aware_damping_respects_the_speed_bound_and_damps_the_overshoot() {
    // With D from Λ, eq. 9 in its general form K⁻¹ D v_max still bounds the speed.
    let mut params = CheckParams::default();
    params.impedance.damping = DampingDesign::InertiaAware { zeta: 1.0 };
    let runs = checks::speed(&params).unwrap();
    for run in &runs {
        let peak = run
            .rows
            .iter()
            .find(|r| r.name.ends_with("peak_max"))
            .unwrap();
        assert!(
            peak.pass,
            "{}: {} > {}",
            peak.name, peak.measured, peak.bound
        );
        assert_eq!(run.torque_violations + run.rate_violations, 0);
    }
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
