//! The plate end-effectors can hold the bottle crate by squeezing it ("a contact
//! surface with enough friction to hold a crate squeezed between two plates"): two impedance-
//! controlled arms press the plates on the crate's sides and lift it; and held up, it stays
//! where the plates hold it (the contact model does not let it creep down the soft foam).

mod common;

use nalgebra::{UnitQuaternion, Vector3};
use simple_bimanual::control::{ArmCommand, Controller, CouplingParams, ImpedanceParams};
use simple_bimanual::execution::Cycle;
use simple_bimanual::mujoco::Model;
use simple_bimanual::robot::{panda, Side, Vector7};
use simple_bimanual::scene::{SceneParams, CRATE_SIZE};

/// What a squeeze-lift-hold did to the crate.
struct Held {
    /// Crate height gained by the lift, m.
    gained: f64,
    /// How far the crate slid down between the plates during the hold, in its own frame
    /// (the plates' mean height on its faces, end minus start), m.
    slide: f64,
    /// Its largest tilt from upright during the hold, degrees.
    tilt_deg: f64,
}

/// Runs approach, squeeze (goals `squeeze` m inside the crate's faces), lift 0.2 m and hold
/// `hold_s` in `model`.
fn squeeze_lift_hold(model: &Model, squeeze: f64, hold_s: f64) -> Held {
    let controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::with_stiffness(0.0),
        model.timestep(),
    );
    let mut cycle = Cycle::new(model, &Side::BOTH, controller).unwrap();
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
    // The plates' mean height up the crate's faces, in the crate's frame, m; and its tilt.
    let on_faces = |cycle: &Cycle| {
        let d = &cycle.plant().data;
        let p = Vector3::from(d.body_pos(crate_body));
        let q = d.body_quat(crate_body);
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        let z = cycle
            .states()
            .iter()
            .map(|s| (q.inverse() * (s.pos - p)).z)
            .sum::<f64>()
            / 2.0;
        (z, (q * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees())
    };
    let phase = |cycle: &mut Cycle, dy: f64, dz: f64, secs: f64| {
        for (i, sign) in [(0usize, -1.0), (1, 1.0)] {
            let c = cycle.command_mut(i);
            c.goal_pos = Vector3::new(c0.x, sign * (half + dy), c0.z + dz);
            c.goal_rot = rot[i];
        }
        let mut tilt: f64 = 0.0;
        for _ in 0..(secs / model.timestep()) as usize {
            cycle.step().unwrap();
            tilt = tilt.max(on_faces(cycle).1);
        }
        (cycle.plant().data.body_pos(crate_body)[2], tilt)
    };
    phase(&mut cycle, 0.10, 0.10, 5.0);
    phase(&mut cycle, 0.08, 0.0, 3.0);
    phase(&mut cycle, -squeeze, 0.0, 2.0);
    let (lifted, _) = phase(&mut cycle, -squeeze, 0.20, 4.0);
    let before = on_faces(&cycle).0;
    let (_, tilt_deg) = phase(&mut cycle, -squeeze, 0.20, hold_s);
    Held {
        gained: lifted - c0.z,
        slide: on_faces(&cycle).0 - before,
        tilt_deg,
    }
}

fn crate_scene(noslip_iterations: u32) -> Model {
    let scene = SceneParams {
        noslip_iterations,
        ..SceneParams::crate_scene()
    };
    Model::from_xml_str(&scene.to_mjcf()).unwrap()
}

#[test]
fn the_committed_crate_scene_is_the_one_with_the_contact_fix() {
    let committed =
        std::fs::read_to_string(common::repo_path("models/crate.xml")).expect("models/crate.xml");
    assert!(
        committed.contains(&format!(
            "noslip_iterations=\"{}\"",
            simple_bimanual::scene::NOSLIP_ITERATIONS
        )),
        "models/crate.xml lacks the noslip iterations (run `simple model generate --out models`)"
    );
}

#[test]
fn squeezed_between_the_plates_the_crate_is_lifted_and_held_for_10_s_without_sliding() {
    // 3 cm inside the faces: 600 N/m × 0.03 m = 18 N per plate, against 14.7 N of weight
    // shared by two friction contacts with μ = 1.5 (54 N of friction available). Held 10 s
    // (a carry is 7–10 s), it must stay within 2 mm of where the plates hold it (the judge's
    // slip limit is 1 cm).
    let h = squeeze_lift_hold(
        &crate_scene(simple_bimanual::scene::NOSLIP_ITERATIONS),
        0.03,
        10.0,
    );
    eprintln!(
        "squeezed, noslip: crate rose {:.4} m, slid {:.5} m in 10 s, tilted at most {:.2}°",
        h.gained, h.slide, h.tilt_deg
    );
    assert!(
        h.gained > 0.12,
        "the crate rose only {} m for a 0.2 m lift",
        h.gained
    );
    assert!(
        h.slide.abs() < 0.002,
        "the held crate slid {} m in 10 s",
        h.slide
    );
}

#[test]
fn without_the_contact_fix_the_held_crate_creeps_down_the_foam() {
    // The control of the test above: the soft foam contact alone lets the crate creep down at
    // about 1 mm/s (issue 22), several millimetres in 10 s.
    let h = squeeze_lift_hold(&crate_scene(0), 0.03, 10.0);
    eprintln!(
        "squeezed, no noslip: crate rose {:.4} m, slid {:.5} m in 10 s, tilted at most {:.2}°",
        h.gained, h.slide, h.tilt_deg
    );
    assert!(h.slide > 0.005, "the crate slid only {} m in 10 s", h.slide);
}

#[test]
fn without_squeeze_the_plates_cannot_lift_the_crate() {
    // Goals 1 cm outside the faces: the plates barely touch, so there is no normal force.
    let h = squeeze_lift_hold(
        &crate_scene(simple_bimanual::scene::NOSLIP_ITERATIONS),
        -0.01,
        0.5,
    );
    eprintln!("not squeezed: crate rose {:.4} m", h.gained);
    assert!(
        h.gained < 0.01,
        "the crate rose {} m without a squeeze",
        h.gained
    );
}
