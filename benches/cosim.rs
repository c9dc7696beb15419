//! Co-simulation throughput: one 1 kHz cycle of the dual-arm crate scene with the SIMPLe
//! policy (GGP at 30 Hz on a real recording), the impedance controller and mj_step, against a
//! raw mj_step of the same scene, both in the same run (target ≥ 0.95 of raw).

mod common;

use criterion::{criterion_group, Criterion};
use simple_bimanual::control::{ArmCommand, Controller, CouplingParams, ImpedanceParams};
use simple_bimanual::execution::ArmPolicy;
use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::policy::{GgpParams, Recording};
use simple_bimanual::robot::Robot;
use simple_bimanual::scene::{SceneParams, Side};

const GROUP: &str = "cosim_vs_step";

fn bench(c: &mut Criterion) {
    let model = Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap();
    let mut group = c.benchmark_group(GROUP);
    // Raw stepping in the same physical situation: the arms hold themselves (ctrl = the last
    // step's qfrc_bias, a copy of 14 numbers), so the contacts are the same as under control.
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    let arms: Vec<_> = Side::BOTH
        .iter()
        .map(|&s| simple_bimanual::robot::ArmHandles::resolve(&model, s).unwrap())
        .collect();
    let mut n = 0usize;
    group.bench_function("mj_step", |b| {
        b.iter(|| {
            for arm in &arms {
                for j in 0..7 {
                    let u = data.qfrc_bias()[arm.dof_adr[j]];
                    data.ctrl_mut()[arm.actuators[j].index()] = u;
                }
            }
            data.step().unwrap();
            n += 1;
            if n.is_multiple_of(5000) {
                data.reset_to_key(model.key("ready").unwrap()).unwrap();
            }
        })
    });

    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/simple-recordings/dual_last.npz");
    let rec = Recording::read(&dir, 30.0, Side::Right)
        .expect("../shared/data/simple-recordings/dual_last.npz");
    let controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::default(),
        model.timestep(),
    );
    let mut robot = Robot::new(&model, &Side::BOTH, controller).unwrap();
    let mut policies: Vec<ArmPolicy> = Side::BOTH
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let p = robot.data.body_pos(robot.arms()[i].base);
            let base = nalgebra::Isometry3::translation(p[0], p[1], p[2]);
            ArmPolicy::new(rec.arm(*s).unwrap().clone(), base, GgpParams::default()).unwrap()
        })
        .collect();
    let mut commands: Vec<ArmCommand> = robot
        .states()
        .iter()
        .map(|s| ArmCommand::hold(s.pos, s.rot, s.q))
        .collect();
    let mut step = 0usize;
    group.bench_function("cosim_cycle", |b| {
        b.iter(|| {
            // The policy runs every 33rd cycle (30 Hz at 1 kHz).
            if step.is_multiple_of(33) {
                for (i, p) in policies.iter_mut().enumerate() {
                    let out = p.update(&robot.states()[i].pos);
                    commands[i].goal_pos = out.goal_world;
                    commands[i].goal_rot = out.goal_rot_world;
                    commands[i].beta = out.beta;
                }
            }
            robot.step(&commands, None).unwrap();
            step += 1;
        })
    });
    group.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    if let (Some(raw), Some(cosim)) = (
        common::median_ns(GROUP, "mj_step"),
        common::median_ns(GROUP, "cosim_cycle"),
    ) {
        println!(
            "\nmedians: mj_step {:.2} µs, co-simulation cycle {:.2} µs → throughput {:.3} of raw (target ≥ 0.95)",
            raw / 1e3,
            cosim / 1e3,
            raw / cosim
        );
    }
}
