//! The controller's compute time per arm per 1 kHz step, as a ratio to one raw `mj_step` of the
//! dual-arm crate scene, both measured in the same run (target: ≤ 5 %).
//!
//! `cargo bench --bench controller` prints both medians and then their ratio.

mod common;

use common::{Harness, Settings};
use simple_bimanual::control::{
    ArmCommand, ArmTorque, Controller, CouplingCommand, CouplingParams, ImpedanceParams,
};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::robot::{panda, ArmHandles, ArmState, Side, StateReader, Vector7};
use simple_bimanual::scene::SceneParams;

fn model() -> Model {
    Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap()
}

fn main() {
    let model = model();
    let mut h = Harness::new("controller_vs_step");

    // One raw physics step of the dual-arm scene, arms holding with gravity compensation.
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    let mut steps = 0;
    let step = h.iter("mj_step", Settings::default(), || {
        data.step().unwrap();
        steps += 1;
        if steps % 2000 == 0 {
            data.reset_to_key(model.key("ready").unwrap()).unwrap();
        }
    });

    // The controller for both arms: read J, M, bias (Λ only where the law asks for it); the
    // law, coupling, limits.
    let arms: Vec<ArmHandles> = Side::BOTH
        .iter()
        .map(|&s| ArmHandles::resolve(&model, s).unwrap())
        .collect();
    let mut reader = StateReader::new(arms, &model);
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    data.step1().unwrap();
    let mut states = vec![ArmState::default(); 2];
    reader.read(&data, &mut states).unwrap();
    let commands: Vec<ArmCommand> = states
        .iter()
        .map(|s| {
            let mut c = ArmCommand::hold(s.pos, s.rot, Vector7::from(panda::Q_READY));
            c.goal_pos.x += 0.1;
            c
        })
        .collect();
    let coupling = CouplingCommand {
        desired_rel: states[1].pos - states[0].pos,
        beta: 1.0,
    };
    let mut controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::default(),
        model.timestep(),
    );
    let mut out = vec![ArmTorque::default(); 2];
    let ctrl = h.iter("controller_two_arms", Settings::default(), || {
        reader.read(&data, &mut states).unwrap();
        controller.compute(&states, &commands, Some(&coupling), &mut out);
        out[0].tau[0]
    });
    match (step, ctrl) {
        (Some(step), Some(ctrl)) => {
            let per_arm = ctrl / 2.0;
            println!(
                "\nmedians: mj_step {:.2} µs, controller (2 arms) {:.2} µs \
                 → per arm per step {:.2} µs = {:.1} % of one mj_step (target ≤ 5 %)",
                step / 1e3,
                ctrl / 1e3,
                per_arm / 1e3,
                100.0 * per_arm / step
            );
        }
        _ if h.measuring() => {
            println!("\n(ratio not printed: both need measuring; run without a filter)")
        }
        _ => {}
    }
}
