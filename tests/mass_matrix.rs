//! The arm's mass block read straight from MuJoCo's sparse `qM` is the block of the dense
//! `mj_fullM` matrix, entry for entry, in every committed scene and at many postures.

use simple_bimanual::mujoco::{Data, Model};
use simple_bimanual::robot::{panda, ArmHandles, ArmState, Side, StateReader};
use simple_bimanual::scene::SceneParams;

/// A reproducible number in [−0.5, 0.5) (no RNG needed for a handful of postures).
fn hash(k: usize) -> f64 {
    ((k as f64 * 12.9898).sin() * 43758.5453).fract() - 0.5
}

/// Posture `k` of arm `side`: the ready posture (k = 0), then joints moved by up to ±0.6 rad
/// but kept inside the Panda's ranges, so both the geometry and the couplings change.
fn posture(k: usize, side: usize) -> [f64; 7] {
    std::array::from_fn(|j| {
        let [lo, hi] = panda::JOINT_RANGE[j];
        let q = panda::Q_READY[j]
            + if k == 0 {
                0.0
            } else {
                1.2 * hash(100 * k + 10 * side + j)
            };
        q.clamp(lo + 0.05, hi - 0.05)
    })
}

#[test]
fn sparse_block_equals_the_dense_mass_matrix_block() {
    const POSTURES: usize = 8;
    for scene in SceneParams::all() {
        let model = Model::from_xml_str(&scene.to_mjcf()).unwrap();
        let nv = model.nv();
        let arms: Vec<ArmHandles> = Side::BOTH
            .iter()
            .map(|&s| ArmHandles::resolve(&model, s).unwrap())
            .collect();
        let mut reader = StateReader::new(arms.clone(), &model);
        let mut data = Data::new(&model).unwrap();
        let mut dense = vec![0.0; nv * nv];
        let mut states = vec![ArmState::default(); arms.len()];
        let mut seen = Vec::new();
        for k in 0..POSTURES {
            data.reset_to_key(model.key("ready").unwrap()).unwrap();
            for (a, arm) in arms.iter().enumerate() {
                for (j, q) in posture(k, a).into_iter().enumerate() {
                    data.qpos_mut()[arm.qpos_adr[j]] = q;
                }
            }
            data.forward().unwrap();
            data.full_mass_matrix(&mut dense).unwrap();
            reader.read(&data, &mut states).unwrap();
            for (arm, state) in arms.iter().zip(&states) {
                let mut worst: f64 = 0.0;
                for (r, &i) in arm.dof_adr.iter().enumerate() {
                    for (c, &j) in arm.dof_adr.iter().enumerate() {
                        worst = worst.max((state.mass[(r, c)] - dense[i * nv + j]).abs());
                    }
                }
                // mj_fullM only copies qM's entries, so the two are the same numbers (the
                // 1e-15 bound is met with room: the difference is exactly zero).
                assert!(
                    worst <= 1e-15,
                    "{} posture {k} {}: sparse and dense blocks differ by {worst}",
                    scene.name,
                    arm.side.name()
                );
                // A real arm block: every joint couples with every other along the chain.
                assert!(state.mass.iter().all(|&m| m != 0.0), "{}", state.mass);
            }
            seen.push(states[0].mass);
        }
        // The postures differ enough to change the inertia, so the comparison covered
        // different matrices, not the same one eight times.
        for w in seen.windows(2) {
            assert!((w[0] - w[1]).norm() > 1e-3 * w[0].norm(), "{}", scene.name);
        }
    }
}

#[test]
fn every_dense_entry_is_found_where_the_model_says() {
    let model = Model::from_xml_str(&SceneParams::handover().to_mjcf()).unwrap();
    let nv = model.nv();
    let mut data = Data::new(&model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    data.forward().unwrap();
    let mut dense = vec![0.0; nv * nv];
    data.full_mass_matrix(&mut dense).unwrap();
    let qm = data.mass_sparse();
    assert_eq!(qm.len(), model.nm());
    let mut stored = 0;
    for i in 0..nv {
        for j in 0..nv {
            let at = model.mass_sparse_index(i, j);
            assert_eq!(at, model.mass_sparse_index(j, i), "M is symmetric");
            let sparse = at.map_or(0.0, |k| qm[k]);
            assert_eq!(sparse, dense[i * nv + j], "M[{i}, {j}]");
            if at.is_some() && i >= j {
                stored += 1;
            }
        }
        assert_eq!(model.mass_sparse_index(i, i), Some(model.dof_mass_adr(i)));
    }
    // Each stored entry of the lower triangle is found exactly once: nM of them.
    assert_eq!(stored, model.nm());
    // The two arms are separate trees: no entry couples them.
    let left = ArmHandles::resolve(&model, Side::Left).unwrap();
    let right = ArmHandles::resolve(&model, Side::Right).unwrap();
    for &i in &left.dof_adr {
        for &j in &right.dof_adr {
            assert_eq!(model.mass_sparse_index(i, j), None);
        }
    }
    // Joint 1 of each arm hangs from the (fixed) base; joint 2 from joint 1.
    assert_eq!(model.dof_parent(left.dof_adr[0]), None);
    assert_eq!(model.dof_parent(left.dof_adr[1]), Some(left.dof_adr[0]));
    assert_eq!(model.mass_sparse_index(nv, 0), None);
}
