//! The plate end-effectors can hold the bottle crate by squeezing it ("a contact
//! surface with enough friction to hold a crate squeezed between two plates"): two impedance-
//! controlled arms press the plates on the crate's sides and lift it.

mod common;

use nalgebra::{UnitQuaternion, Vector3};
use simple_bimanual::control::{ArmCommand, Controller, CouplingParams, ImpedanceParams};
use simple_bimanual::execution::Cycle;
use simple_bimanual::mujoco::Model;
use simple_bimanual::robot::{panda, Side, Vector7};
use simple_bimanual::scene::CRATE_SIZE;

/// Runs approach, squeeze (goals `squeeze` m inside the crate's faces), lift 0.2 m and hold;
/// returns (crate height gained after the lift, crate drop during the 2 s hold), m.
fn lift(squeeze: f64) -> (f64, f64) {
    let model = Model::from_xml_file(common::repo_path("models/crate.xml")).unwrap();
    let controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::with_stiffness(0.0),
        model.timestep(),
    );
    let mut cycle = Cycle::new(&model, &Side::BOTH, controller).unwrap();
    let crate_body = model.body("crate").unwrap();
    let c0 = Vector3::from(cycle.plant().data.body_pos(crate_body));
    let half = CRATE_SIZE[1] / 2.0;
    // Plate normals: the left plate faces +y, the right one −y.
    let rot = [
        UnitQuaternion::from_euler_angles(-std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
    ];
    for i in 0..2 {
        let s = cycle.states()[i].clone();
        *cycle.command_mut(i) = ArmCommand::hold(s.pos, s.rot, Vector7::from(panda::Q_READY));
    }
    let mut phase = |dy: f64, dz: f64, secs: f64| {
        for (i, sign) in [(0usize, -1.0), (1, 1.0)] {
            let c = cycle.command_mut(i);
            c.goal_pos = Vector3::new(c0.x, sign * (half + dy), c0.z + dz);
            c.goal_rot = rot[i];
        }
        for _ in 0..(secs / model.timestep()) as usize {
            cycle.step().unwrap();
        }
        cycle.plant().data.body_pos(crate_body)[2]
    };
    phase(0.10, 0.10, 5.0);
    phase(0.08, 0.0, 3.0);
    phase(-squeeze, 0.0, 2.0);
    let lifted = phase(-squeeze, 0.20, 4.0);
    let held = phase(-squeeze, 0.20, 2.0);
    (lifted - c0.z, lifted - held)
}

#[test]
fn squeezed_between_the_plates_the_crate_is_lifted_and_held() {
    // 3 cm inside the faces: 600 N/m × 0.03 m = 18 N per plate, against 19.6 N of weight shared
    // by two friction contacts with μ = 1.5 (54 N of friction available).
    let (gained, dropped) = lift(0.03);
    eprintln!("squeezed: crate rose {gained:.4} m, then dropped {dropped:.5} m in 2 s");
    assert!(
        gained > 0.12,
        "the crate rose only {gained} m for a 0.2 m lift"
    );
    assert!(dropped.abs() < 0.002, "the held crate slipped {dropped} m");
}

#[test]
fn without_squeeze_the_plates_cannot_lift_the_crate() {
    // Goals 1 cm outside the faces: the plates barely touch, so there is no normal force.
    let (gained, _) = lift(-0.01);
    eprintln!("not squeezed: crate rose {gained:.4} m");
    assert!(gained < 0.01, "the crate rose {gained} m without a squeeze");
}
