//! The controller's compute time per arm per 1 kHz step, as a ratio to one raw `mj_step` of the
//! dual-arm crate scene, both measured in the same run (target: ≤ 5 %).
//!
//! `cargo bench --bench controller` prints criterion's estimates and then the ratio of the
//! medians.

mod common;

use criterion::{black_box, criterion_group, Criterion};
use simple_bimanual::control::{
    ArmCommand, ArmTorque, Controller, CouplingCommand, CouplingParams, ImpedanceParams,
};
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::robot::{panda, ArmHandles, ArmState, Side, StateReader, Vector7};
use simple_bimanual::scene::SceneParams;

const GROUP: &str = "controller_vs_step";

fn model() -> Model {
    Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap()
}

fn bench(c: &mut Criterion) {
    let model = model();
    let mut group = c.benchmark_group(GROUP);

    // One raw physics step of the dual-arm scene, arms holding with gravity compensation.
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    let mut steps = 0;
    group.bench_function("mj_step", |b| {
        b.iter(|| {
            data.step().unwrap();
            steps += 1;
            if steps % 2000 == 0 {
                data.reset_to_key(model.key("ready").unwrap()).unwrap();
            }
        })
    });

    // The controller for both arms: read J, M, Λ, bias; the law, coupling, limits.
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
    group.bench_function("controller_two_arms", |b| {
        b.iter(|| {
            reader.read(&data, &mut states).unwrap();
            controller.compute(&states, &commands, Some(&coupling), &mut out);
            black_box(&out);
        })
    });
    group.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    match (
        common::median_ns(GROUP, "mj_step"),
        common::median_ns(GROUP, "controller_two_arms"),
    ) {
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
        _ => println!("\n(ratio not printed: criterion estimates not found; run without a filter)"),
    }
}
