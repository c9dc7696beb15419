//! MuJoCo errors and silent resets come back as `Err`, never as an abort, a hang or a reset run.

mod common;

use simple_bimanual::mujoco::{Data, MjError, Model, Warning};

#[test]
fn stack_overflow_during_a_step_is_an_error_and_the_process_carries_on() {
    let small = Model::from_xml_str(common::STACK_TOO_SMALL).expect("the model itself is valid");
    let mut data = Data::new(&small).expect("makeData succeeds: the stack is only used by a step");
    // The upper box lands on the lower one within 0.2 s; their contacts overflow the stack.
    let err = (0..100)
        .find_map(|_| data.step().err())
        .expect("two boxes in contact overflow a 300-number stack");
    assert!(
        data.time() > 0.0,
        "the error came from a step, not from the initial state"
    );
    match &err {
        MjError::Engine { message } => assert!(
            message.to_lowercase().contains("stack"),
            "unexpected MuJoCo message {message:?}"
        ),
        other => panic!("expected an engine error, got {other:?}"),
    }
    // The failed state is refused until it is reset ...
    assert!(data.is_poisoned());
    assert!(matches!(data.step(), Err(MjError::Poisoned { .. })));
    drop(data);

    // ... and the process is still alive: a fresh Data of a sound model simulates normally.
    let model = Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap();
    let mut fresh = Data::new(&model).unwrap();
    for _ in 0..500 {
        fresh.step().expect("a sound model steps");
    }
    assert!((fresh.time() - 0.5).abs() < 1e-9);
    // The box has fallen from 0.3 m under gravity onto the floor (its half-size is 0.05 m).
    let box_body = model.body("box").unwrap();
    let z = fresh.body_pos(box_body)[2];
    assert!(z < 0.3 - 0.05 && z > 0.0, "box at z = {z}");
}

#[test]
fn nan_control_is_reported_instead_of_silently_zeroed() {
    let model = Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap();
    let mut data = Data::new(&model).unwrap();
    for _ in 0..10 {
        data.step().unwrap();
    }
    let t = data.time();
    data.ctrl_mut()[1] = f64::NAN;
    match data.step() {
        Err(MjError::Unstable {
            warning: Warning::BadCtrl,
            index,
            time,
        }) => {
            assert_eq!(index, 1, "MuJoCo names the bad control");
            assert_eq!(time, t, "the error carries the time of the failed step");
        }
        other => panic!("expected a bad-control error, got {other:?}"),
    }
    assert!(matches!(data.step(), Err(MjError::Poisoned { .. })));
    // After a reset the same Data is usable again and its counters are clear.
    data.reset();
    assert_eq!(data.warning_count(Warning::BadCtrl), 0);
    data.step().unwrap();
}

#[test]
fn nan_state_is_reported_instead_of_silently_reset() {
    let model = Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap();
    let mut data = Data::new(&model).unwrap();
    for _ in 0..100 {
        data.step().unwrap();
    }
    data.qvel_mut()[0] = f64::INFINITY;
    let err = data
        .step()
        .expect_err("an infinite velocity must not be accepted");
    assert!(
        matches!(
            err,
            MjError::Unstable {
                warning: Warning::BadQvel | Warning::BadQacc,
                ..
            }
        ),
        "got {err:?}"
    );
}

#[test]
fn divergence_from_a_huge_torque_is_an_error() {
    // An unlimited motor driven far beyond anything physical makes qacc blow past MuJoCo's
    // 1e10 "bad number" threshold; 2.2.2 would reset the data and continue from t = 0.
    let xml = common::PENDULUM_AND_BOX.replace(r#"ctrllimited="true" ctrlrange="-5 5""#, "");
    let model = Model::from_xml_str(&xml).unwrap();
    let mut data = Data::new(&model).unwrap();
    data.ctrl_mut()[2] = 1e14;
    let mut outcome = Ok(());
    for _ in 0..100 {
        outcome = data.step();
        if outcome.is_err() {
            break;
        }
    }
    assert!(
        matches!(outcome, Err(MjError::Unstable { .. })),
        "got {outcome:?}"
    );
    assert!(data.is_poisoned());
}

#[test]
fn bad_xml_is_a_load_error_with_the_line_number() {
    let xml = "<mujoco>\n  <worldbody>\n    <body>\n      <geom size=\"0.1\"/>\n    </bodyx>\n  </worldbody>\n</mujoco>\n";
    let err = Model::from_xml_str(xml).expect_err("mismatched tags");
    let MjError::Load { message, .. } = &err else {
        panic!("expected a load error, got {err:?}")
    };
    assert!(message.contains("Line number=3"), "{message}");

    let unknown_attr =
        "<mujoco>\n<worldbody>\n<geom size=\"0.1\" colour=\"red\"/>\n</worldbody>\n</mujoco>";
    let err = Model::from_xml_str(unknown_attr).expect_err("unknown attribute");
    assert!(err.to_string().contains("line 3"), "{err}");
}

#[test]
fn unknown_names_are_typed_errors() {
    let model = Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap();
    assert!(model.joint("left_joint2").is_ok());
    for err in [
        model.joint("left_joint9").map(|_| ()),
        model.site("nope").map(|_| ()),
        model.actuator("").map(|_| ()),
        model.body("a\0b").map(|_| ()),
        model.key("missing").map(|_| ()),
    ] {
        assert!(
            matches!(err, Err(MjError::UnknownName { .. })),
            "got {err:?}"
        );
    }
}
