//! Every bound of `simple check-safety` can fail: the controller checks are run with a law
//! deliberately broken in one way (no saturation, the inertia-aware damping with only the
//! speed form of eq. 9 as before the fix, the torque clamp or the rate limiter removed, the
//! coupling unsaturated), and the check must exit 1 naming the bound that law breaks — while
//! the same scenario under the law as shipped passes.

mod common;

use common::scratch_dir;

use std::process::Command;

use simple_bimanual::control::stiffness::Saturation;
use simple_bimanual::experiment::config::DampingChoice;
use simple_bimanual::experiment::controller_checks::{checks, CheckParams, CheckRun};
use simple_bimanual::experiment::safety;

/// Writes the runs' safety rows and runs `simple check-safety` on them: (exit code, output).
fn check(name: &str, runs: &[CheckRun]) -> (Option<i32>, String) {
    let dir = scratch_dir(name);
    let rows: Vec<_> = runs.iter().flat_map(|r| r.safety.iter().cloned()).collect();
    safety::write(&dir, &rows).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_simple"))
        .arg("check-safety")
        .arg(&dir)
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
    (o.status.code(), said)
}

/// The bounds named on the `over:` lines of a check's output.
fn over(said: &str) -> Vec<&'static str> {
    safety::CHECKS
        .iter()
        .copied()
        .filter(|name| {
            said.lines()
                .filter(|l| l.trim_start().starts_with("over:"))
                .any(|l| l.contains(&format!(" {name} ")))
        })
        .collect()
}

fn params(edit: impl FnOnce(&mut CheckParams)) -> CheckParams {
    let mut p = CheckParams::default();
    edit(&mut p);
    p
}

#[test]
fn without_saturation_the_spring_force_torque_and_speed_bounds_fail() {
    let shipped = checks::speed(&CheckParams::default()).unwrap();
    let (code, said) = check("shipped-speed", &shipped);
    assert_eq!(code, Some(0), "{said}");
    let broken = checks::speed(&params(|p| p.controller.saturation = Saturation::Off)).unwrap();
    let (code, said) = check("off-speed", &broken);
    assert_eq!(code, Some(1), "{said}");
    let named = over(&said);
    for bound in ["spring force", "spring torque", "end-effector speed"] {
        assert!(named.contains(&bound), "{bound} not named: {said}");
    }
}

#[test]
fn the_inertia_aware_damping_breaks_the_static_bound_with_the_speed_form_alone() {
    // Before the fix the law saturated Δx by eq. 9's speed form only: with D = 2ζ√(ΛK) the
    // spring then reaches ζ √Λ F_max, above 30 N for a Cartesian inertia over 1 kg.
    let inertia = |s: Saturation| {
        params(|p| {
            p.controller.damping = DampingChoice::InertiaAware;
            p.controller.saturation = s;
        })
    };
    let (code, said) = check(
        "inertia-speed-only",
        &checks::speed(&inertia(Saturation::SpeedOnly)).unwrap(),
    );
    assert_eq!(code, Some(1), "{said}");
    assert_eq!(over(&said), vec!["spring force"], "{said}");
    let fixed = checks::speed(&inertia(Saturation::Norm)).unwrap();
    let (code, said) = check("inertia-norm", &fixed);
    assert_eq!(code, Some(0), "{said}");
    // The fixed law holds the spring at exactly F_max in the step (it saturates).
    let spring = fixed
        .iter()
        .flat_map(|r| &r.safety)
        .map(|r| r.peaks.spring_force_n)
        .fold(0.0, f64::max);
    assert!((spring - 30.0).abs() < 1e-6, "{spring}");
}

#[test]
fn without_saturation_the_wall_is_pressed_beyond_the_static_bound() {
    let (code, said) = check("wall", &[checks::force(&CheckParams::default()).unwrap()]);
    assert_eq!(code, Some(0), "{said}");
    let broken = checks::force(&params(|p| p.controller.saturation = Saturation::Off)).unwrap();
    let (code, said) = check("wall-off", &[broken]);
    assert_eq!(code, Some(1), "{said}");
    assert!(over(&said).contains(&"static contact force"), "{said}");
}

#[test]
fn without_the_torque_clamp_or_the_rate_limiter_the_torque_bounds_fail() {
    // Unsaturated, the speed step demands more than the wrist's 12 Nm: the clamp acts (a
    // warning), and without it the torque sent is over the Panda's limit.
    let clamped = checks::speed(&params(|p| p.controller.saturation = Saturation::Off)).unwrap();
    let (_, said) = check("clamped", &clamped);
    assert!(!over(&said).contains(&"joint torque sent"), "{said}");
    assert!(
        said.contains("warning: the law demanded more than the Panda gives"),
        "{said}"
    );
    let demand = clamped
        .iter()
        .flat_map(|r| &r.safety)
        .map(|r| r.peaks.torque_demand_ratio)
        .fold(0.0, f64::max);
    assert!(demand > 1.0, "the demand reached only {demand} τ_max");
    let no_clamp = checks::speed(&params(|p| {
        p.controller.saturation = Saturation::Off;
        p.controller.joint_torque_max_nm = [1000.0; 7];
    }))
    .unwrap();
    let (code, said) = check("no-clamp", &no_clamp);
    assert_eq!(code, Some(1), "{said}");
    assert!(over(&said).contains(&"joint torque sent"), "{said}");
    // The goal's step asks for a torque step far above 1 Nm per cycle: without the limiter
    // it is sent as asked.
    let no_limiter =
        checks::speed(&params(|p| p.controller.torque_rate_max_nm_per_s = 1e9)).unwrap();
    let (code, said) = check("no-limiter", &no_limiter);
    assert_eq!(code, Some(1), "{said}");
    assert_eq!(over(&said), vec!["torque rate sent"], "{said}");
}

#[test]
fn an_unsaturated_coupling_spring_exceeds_its_bound() {
    // The coupling saturated at 5 mm (4 N at 800 N/m): the 5 cm drag of the coupling check
    // stretches it beyond, which only the saturation keeps at 4 N.
    let tight = |s: Saturation| {
        params(|p| {
            p.controller.coupling_max_error_m = 0.005;
            p.controller.saturation = s;
        })
    };
    let (code, said) = check(
        "coupling",
        &checks::coupling(&tight(Saturation::Norm)).unwrap(),
    );
    assert_eq!(code, Some(0), "{said}");
    let (code, said) = check(
        "coupling-off",
        &checks::coupling(&tight(Saturation::Off)).unwrap(),
    );
    assert_eq!(code, Some(1), "{said}");
    assert!(over(&said).contains(&"coupling spring"), "{said}");
}
