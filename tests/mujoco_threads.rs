//! One `Model` shared by threads, one `Data` per thread: bit-identical to serial stepping.

mod common;

use simple_bimanual::mujoco::{Data, Model};

/// Steps `data` for `steps` steps under a state-dependent controller (a PD law towards a
/// moving target that differs per `run`), and returns the whole trajectory of qpos and qvel.
fn simulate(model: &Model, run: usize, steps: usize) -> (Vec<f64>, usize) {
    let mut data = Data::new(model).unwrap();
    let mut contact_steps = 0;
    let mut trace = Vec::with_capacity(steps * (model.nq() + model.nv()));
    for k in 0..steps {
        data.step1().unwrap();
        let t = data.time();
        for i in 0..model.nu() {
            let target = 0.5 * ((1.0 + run as f64) * t + i as f64).sin();
            let u = 30.0 * (target - data.qpos()[i]) - 2.0 * data.qvel()[i] + data.qfrc_bias()[i];
            data.ctrl_mut()[i] = u;
        }
        data.step2().unwrap();
        contact_steps += usize::from(!data.contacts().is_empty());
        if k % 10 == 0 {
            trace.extend_from_slice(data.qpos());
            trace.extend_from_slice(data.qvel());
        }
    }
    (trace, contact_steps)
}

fn bits((trace, contact_steps): (Vec<f64>, usize)) -> (Vec<u64>, usize) {
    (trace.iter().map(|x| x.to_bits()).collect(), contact_steps)
}

#[test]
fn parallel_stepping_is_bit_identical_to_serial() {
    let model = Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap();
    const STEPS: usize = 3000;
    let serial: Vec<(Vec<u64>, usize)> = (0..2).map(|r| bits(simulate(&model, r, STEPS))).collect();

    let parallel: Vec<(Vec<u64>, usize)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|r| {
                let model = &model;
                s.spawn(move || bits(simulate(model, r, STEPS)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });

    // The two runs differ from each other (so the comparison below is not trivially true) ...
    assert_ne!(serial[0], serial[1]);
    // ... and each matches its serial twin bit for bit.
    assert_eq!(serial, parallel);
    // The box was in contact for most of the run, so the contact solver took part.
    assert!(serial[0].1 > STEPS / 2, "contact in {} steps", serial[0].1);
}
