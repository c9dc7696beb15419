//! The safe wrapper returns what MuJoCo computes, with the shapes and frames it documents.

mod common;

use simple_bimanual::mujoco::{Data, Integrator, JointType, Model, ObjKind};

fn model() -> Model {
    Model::from_xml_str(common::PENDULUM_AND_BOX).unwrap()
}

#[test]
fn string_and_file_loads_give_the_same_model() {
    let dir = std::env::temp_dir().join(format!("simple-wrapper-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pendulum.xml");
    std::fs::write(&path, common::PENDULUM_AND_BOX).unwrap();
    let from_file = Model::from_xml_file(&path).unwrap();
    let from_str = model();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        (
            from_file.nq(),
            from_file.nv(),
            from_file.nu(),
            from_file.nbody()
        ),
        (
            from_str.nq(),
            from_str.nv(),
            from_str.nu(),
            from_str.nbody()
        )
    );
    assert_eq!((from_str.nq(), from_str.nv(), from_str.nu()), (10, 9, 3));
    assert_eq!(from_str.timestep(), 0.001);
    assert_eq!(from_str.integrator(), Integrator::Implicit);
    assert_eq!(from_str.names(ObjKind::Actuator).len(), 3);
}

#[test]
fn model_queries_resolve_joints_and_actuators() {
    let m = model();
    let j3 = m.joint("left_joint3").unwrap();
    assert_eq!(m.joint_type(j3), JointType::Hinge);
    assert_eq!(m.joint_qpos_adr(j3), 2);
    assert_eq!(m.joint_dof_adr(j3), 2);
    let free = m.joint("box_free").unwrap();
    assert_eq!(m.joint_type(free), JointType::Free);
    assert_eq!(m.joint_qpos_adr(free), 3);
    let a3 = m.actuator("left_motor3").unwrap();
    assert_eq!(m.actuator_joint(a3), Some(j3));
    assert_eq!(m.actuator_ctrl_range(a3), Some([-5.0, 5.0]));
    assert_eq!(m.joint_range(j3), None);
    let link3 = m.body("link3").unwrap();
    assert_eq!(m.body_mass(link3), 0.5);
    assert_eq!(m.name(ObjKind::Body, link3.index()), Some("link3"));
}

#[test]
fn site_jacobian_matches_finite_differences_of_the_site_position() {
    let m = model();
    let key = m.key("bent").unwrap();
    let site = m.site("left_ee").unwrap();
    let mut d = Data::new(&m).unwrap();
    d.reset_to_key(key).unwrap();
    d.forward().unwrap();
    let nv = m.nv();
    let mut jacp = vec![0.0; 3 * nv];
    let mut jacr = vec![0.0; 3 * nv];
    d.jac_site(site, Some(&mut jacp), Some(&mut jacr)).unwrap();
    // Hinge joints 0..3 have qpos address == dof address, so a small change of qpos[j] is a
    // displacement along dof j. Central differences have error O(h²) ≈ 1e-12 here.
    let h = 1e-6;
    for j in 0..3 {
        let mut plus = [0.0; 3];
        let mut minus = [0.0; 3];
        for (sign, out) in [(1.0, &mut plus), (-1.0, &mut minus)] {
            d.reset_to_key(key).unwrap();
            d.qpos_mut()[j] += sign * h;
            d.forward().unwrap();
            *out = d.site_pos(site);
        }
        for r in 0..3 {
            let fd = (plus[r] - minus[r]) / (2.0 * h);
            assert!(
                (fd - jacp[r * nv + j]).abs() < 1e-8,
                "dof {j} row {r}: {fd} vs {}",
                jacp[r * nv + j]
            );
        }
    }
    // The third joint turns about z in the frame of link3; the first two about y.
    assert!(jacr[nv] > 0.99 && jacr[nv + 1] > 0.99);
    // The free box does not move the site.
    assert!(jacp
        .iter()
        .enumerate()
        .all(|(i, v)| i % nv < 3 || *v == 0.0));

    // mj_jac at the site's position on its body is the same Jacobian.
    d.reset_to_key(key).unwrap();
    d.forward().unwrap();
    let mut jacp2 = vec![0.0; 3 * nv];
    d.jac(m.site_body(site), d.site_pos(site), Some(&mut jacp2), None)
        .unwrap();
    assert_eq!(jacp, jacp2);
}

#[test]
fn mass_matrix_is_symmetric_positive_and_solve_inverts_it() {
    let m = model();
    let mut d = Data::new(&m).unwrap();
    d.reset_to_key(m.key("bent").unwrap()).unwrap();
    d.forward().unwrap();
    let nv = m.nv();
    let mut mass = vec![0.0; nv * nv];
    d.full_mass_matrix(&mut mass).unwrap();
    for i in 0..nv {
        assert!(mass[i * nv + i] > 0.0);
        for j in 0..nv {
            assert_eq!(mass[i * nv + j], mass[j * nv + i]);
        }
    }
    // The free box's translational block is its mass times the identity.
    for i in 3..6 {
        assert!((mass[i * nv + i] - 0.3).abs() < 1e-12);
    }
    // Two right-hand sides at once: x = M⁻¹ (M e_k) = e_k.
    let mut rhs = vec![0.0; 2 * nv];
    for (c, k) in [(0, 1), (1, 7)] {
        for i in 0..nv {
            rhs[c * nv + i] = mass[i * nv + k];
        }
    }
    d.solve_mass(&mut rhs).unwrap();
    for (c, k) in [(0, 1), (1, 7)] {
        for i in 0..nv {
            let want = if i == k { 1.0 } else { 0.0 };
            assert!((rhs[c * nv + i] - want).abs() < 1e-12);
        }
    }
    assert!(d.full_mass_matrix(&mut [0.0; 3]).is_err());
    assert!(d.solve_mass(&mut vec![0.0; nv + 1]).is_err());
}

#[test]
fn gravity_compensation_through_qfrc_bias_holds_the_pendulum() {
    // τ = qfrc_bias at zero velocity is exactly the gravity torque, so the arm must not move.
    let m = model();
    let mut d = Data::new(&m).unwrap();
    d.reset_to_key(m.key("bent").unwrap()).unwrap();
    let q0: Vec<f64> = d.qpos()[..3].to_vec();
    for _ in 0..1000 {
        d.step1().unwrap();
        for i in 0..3 {
            d.ctrl_mut()[i] = d.qfrc_bias()[i];
        }
        d.step2().unwrap();
    }
    // The box falls meanwhile but does not reach the links, so only numerical drift remains.
    for (i, (q, q_start)) in d.qpos()[..3].iter().zip(&q0).enumerate() {
        assert!((q - q_start).abs() < 1e-6, "joint {i} drifted");
    }
    // Without the compensation the first joint falls.
    d.reset_to_key(m.key("bent").unwrap()).unwrap();
    for _ in 0..200 {
        d.step().unwrap();
    }
    assert!((d.qpos()[0] - q0[0]).abs() > 0.01);
}

#[test]
fn contacts_and_applied_forces_are_visible() {
    let m = model();
    let mut d = Data::new(&m).unwrap();
    let box_body = m.body("box").unwrap();
    // Let the box land on the floor.
    for _ in 0..1000 {
        d.step().unwrap();
    }
    let floor = m.geom("floor").unwrap();
    let box_geom = m.geom("box_geom").unwrap();
    let on_floor = d
        .contacts()
        .iter()
        .filter(|c| {
            let (a, b) = c.geoms();
            (a, b) == (floor, box_geom) || (b, a) == (floor, box_geom)
        })
        .count();
    assert!(on_floor >= 1, "the resting box touches the floor");
    // An upward force of 2·m·g on the box lifts it.
    let z0 = d.body_pos(box_body)[2];
    let mg = 0.3 * 9.81;
    d.xfrc_applied_mut()[6 * box_body.index() + 2] = 2.0 * mg;
    for _ in 0..200 {
        d.step().unwrap();
    }
    assert!(d.body_pos(box_body)[2] > z0 + 0.01);
    assert_eq!(d.xfrc_applied().len(), 6 * m.nbody());
}

#[test]
fn library_is_the_version_the_bindings_were_made_for() {
    use simple_bimanual::mujoco::{library_version, HEADER_VERSION};
    assert_eq!(HEADER_VERSION, 222);
    assert_eq!(library_version(), HEADER_VERSION);
}
