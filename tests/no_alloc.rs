//! The 1 kHz control cycle allocates nothing: `Robot::step` (mj_step1, state read, the
//! controller for both arms with coupling, mj_step2) is measured with allocation-counter.

use simple_bimanual::control::{
    ArmCommand, Controller, CouplingCommand, CouplingParams, ImpedanceParams,
};
use simple_bimanual::execution::Cycle;
use simple_bimanual::mujoco::Model;
use simple_bimanual::robot::{panda, Side, Vector7};
use simple_bimanual::scene::SceneParams;

#[test]
fn control_cycle_does_not_allocate() {
    let model = Model::from_xml_str(&SceneParams::crate_scene().to_mjcf()).unwrap();
    let controller = Controller::new(
        2,
        ImpedanceParams::default(),
        CouplingParams::default(),
        model.timestep(),
    );
    let mut cycle = Cycle::new(&model, &Side::BOTH, controller).unwrap();
    for i in 0..2 {
        let s = cycle.states()[i].clone();
        *cycle.command_mut(i) = ArmCommand::hold(s.pos, s.rot, Vector7::from(panda::Q_READY));
    }
    cycle.command_mut(1).goal_pos.x += 0.2;
    cycle.set_coupling(Some(CouplingCommand {
        desired_rel: cycle.command(1).goal_pos - cycle.command(0).goal_pos,
        beta: 1.0,
    }));
    // Warm up, then count over 1000 cycles.
    for _ in 0..10 {
        cycle.step().unwrap();
    }
    let start = cycle.states()[1].pos;
    let info = allocation_counter::measure(|| {
        for _ in 0..1000 {
            cycle.step().unwrap();
        }
    });
    assert_eq!(
        info.count_total, 0,
        "{} allocations in 1000 cycles",
        info.count_total
    );
    // The loop was real: the right arm moved towards its goal.
    assert!((cycle.states()[1].pos - start).norm() > 0.05);
}
