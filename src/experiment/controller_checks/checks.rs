//! The controller checks themselves, each a short MuJoCo run of the dual-Panda scene: speed
//! and force bounds of the safety saturation (eq. 9, 14), teaching mode, stiffness regulation
//! (eq. 15) and dual-arm coupling (eq. 16–17).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::harness::Harness;
use super::{CheckParams, CheckRow, CheckRun};
use crate::control::stiffness::PAPER_DISPLACEMENT_LINEAR;
use crate::control::{regulation_factor, ArmCommand, CouplingCommand};
use crate::mujoco::{MjError, Model};
use crate::robot::Side;
use crate::scene::{Fixture, SceneParams};

fn dual_panda() -> Result<Model, MjError> {
    Model::from_xml_str(&SceneParams::dual_panda().to_mjcf())
}

const RIGHT: usize = 1;

/// speed: a step of the goal 0.4 m away in free space; the peak TCP speed must stay within
/// [0.5, 1.1]·v_max. Then the same for a 1 rad rotation with the angular bounds.
pub fn speed(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let model = dual_panda()?;
    let v_max = params.impedance().limits.linear.v_max;
    let w_max = params.impedance().limits.angular.v_max;

    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let start = h.cycle.states()[RIGHT].pos;
    // Forward and down, inside the workspace: |d| = step_distance.
    let dir = Vector3::new(0.5, 0.0, -(0.75f64).sqrt());
    let goal = start + dir * params.step_distance_m;
    h.cycle.command_mut(RIGHT).goal_pos = goal;
    let (mut peak, mut overshoot) = (0.0f64, 0.0f64);
    let n = (3.0 / model.timestep()) as usize;
    for _ in 0..n {
        h.run(model.timestep())?;
        let s = &h.cycle.states()[RIGHT];
        peak = peak.max(s.twist.fixed_rows::<3>(0).norm());
        overshoot = overshoot.max((s.pos - goal).dot(&dir));
    }
    let err = (h.cycle.states()[RIGHT].pos - h.cycle.command(RIGHT).goal_pos).norm();
    let lin = CheckRun::new(
        "speed_linear",
        h.finish(),
        vec![
            CheckRow::at_most("speed_linear_peak_max", peak, 1.1 * v_max, "m/s"),
            CheckRow::at_least("speed_linear_peak_min", peak, 0.5 * v_max, "m/s"),
            CheckRow::at_most("speed_linear_final_error", err, 0.005, "m"),
            // How far it runs past the goal: the damping design's signature. The paper's D = 2√K
            // is critical for 1 kg only, so the 3–4 kg arm overshoots; it must stay below Δx_max.
            CheckRow::at_most(
                "speed_linear_overshoot",
                overshoot,
                PAPER_DISPLACEMENT_LINEAR,
                "m",
            ),
        ],
    );

    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let rot = h.cycle.states()[RIGHT].rot;
    let turn = UnitQuaternion::from_scaled_axis(Vector3::z() * params.step_rotation_rad);
    h.cycle.command_mut(RIGHT).goal_rot = turn * rot;
    let mut peak = 0.0f64;
    let n = (6.0 / model.timestep()) as usize;
    for _ in 0..n {
        h.run(model.timestep())?;
        peak = peak.max(h.cycle.states()[RIGHT].twist.fixed_rows::<3>(3).norm());
    }
    let err = h.cycle.states()[RIGHT]
        .rot
        .angle_to(&h.cycle.command(RIGHT).goal_rot);
    let ang = CheckRun::new(
        "speed_angular",
        h.finish(),
        vec![
            CheckRow::at_most("speed_angular_peak_max", peak, 1.1 * w_max, "rad/s"),
            CheckRow::at_least("speed_angular_peak_min", peak, 0.5 * w_max, "rad/s"),
            CheckRow::at_most("speed_angular_final_error", err, 0.02, "rad"),
        ],
    );
    Ok(vec![lin, ang])
}

/// The longest the wall press is held for the contact to settle, s.
const WALL_SETTLE_MAX_S: f64 = 12.0;
/// The plate counts as still below this TCP speed, m/s (the foam's creep falls under it
/// about 6 s into the press).
const WALL_STILL_M_PER_S: f64 = 2e-4;
/// ... held for this long, s; the contact force is averaged over this window.
const WALL_STILL_FOR_S: f64 = 0.5;

/// The largest force along `n` that the joints' Coulomb friction alone can hold at the
/// posture of Jacobian `jac`: a static end-effector force F along n loads joint i with
/// (J_vᵀ n)_i |F|, and friction holds at most its frictionloss there, so the force the
/// actuators do not make is at most min_i τ_f,i / |(J_vᵀ n)_i| (the Panda's identified friction,
/// `panda::JOINT_FRICTION_LOSS`, as in the scene).
pub fn friction_force_bound(jac: &crate::robot::Matrix6x7, n: &Vector3<f64>) -> f64 {
    let load = jac.fixed_rows::<3>(0).transpose() * n;
    (0..7)
        .filter(|&i| load[i].abs() > 1e-9)
        .map(|i| crate::robot::panda::JOINT_FRICTION_LOSS[i] / load[i].abs())
        .fold(f64::INFINITY, f64::min)
}

/// force: the right plate is pressed onto a rigid block with the goal 0.3 m behind its
/// surface, so that the spring is saturated at F_max (eq. 14). The press is held until the
/// plate is still (the foam relaxes for several seconds, during which joint friction resists
/// the plate being pushed back and the contact reads up to 2.3 N above the spring), then the
/// contact force is averaged: it must be F_max within what the joints' friction can hold at
/// that posture (no static force from the nullspace projector or anything else).
pub fn force(params: &CheckParams) -> Result<CheckRun, MjError> {
    let mut scene = SceneParams::dual_panda();
    let base = scene.base_pos(Side::Right);
    // The TCP at the ready pose is at (0.307, 0, 0.540) in the arm frame, pointing down.
    let top = 0.40;
    scene.fixtures.push(Fixture {
        name: "wall".to_owned(),
        size: [0.25, 0.25, top],
        pos: [base[0] + 0.307, base[1], top / 2.0],
    });
    let model = Model::from_xml_str(&scene.to_mjcf())?;
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    let start = h.cycle.states()[RIGHT].pos;
    h.cycle.command_mut(RIGHT).goal_pos =
        Vector3::new(start.x, start.y, top - params.wall_goal_depth_m);
    h.run(1.0)?;
    let dt = model.timestep();
    let window = (WALL_STILL_FOR_S / dt).round() as usize;
    let (mut still, mut sum, mut held) = (0usize, Vector3::zeros(), 1.0);
    while held < WALL_SETTLE_MAX_S && still < window {
        h.run(dt)?;
        held += dt;
        let speed = h.cycle.states()[RIGHT].twist.fixed_rows::<3>(0).norm();
        if speed < WALL_STILL_M_PER_S {
            still += 1;
            sum += h.ee_contact_force(RIGHT);
        } else {
            (still, sum) = (0, Vector3::zeros());
        }
    }
    let mean = if still > 0 {
        sum / still as f64
    } else {
        h.ee_contact_force(RIGHT)
    };
    let steady = mean.norm();
    let friction = friction_force_bound(&h.cycle.states()[RIGHT].jac, &mean.normalize());
    let f_max = params.impedance().limits.linear.f_max;
    let mut run = CheckRun::new(
        "force_wall",
        h.finish(),
        vec![
            CheckRow::at_most("force_wall_steady", steady, f_max + friction, "N"),
            // The plate must actually be pressing (the contact is real).
            CheckRow::at_least("force_wall_contact", steady, 0.5 * f_max, "N"),
            // ... and still: the force is a static one.
            CheckRow::at_most("force_wall_settle_time", held, WALL_SETTLE_MAX_S - dt, "s"),
        ],
    );
    // The pressing arm's static force goes to safety.csv, where `check-safety` bounds it.
    for row in run.safety.iter_mut().filter(|r| r.arm == Side::Right) {
        row.static_contact_force_n = Some(steady);
    }
    Ok(run)
}

/// teach: in teaching mode a 10 N push moves the end-effector; with no force it holds still.
pub fn teach(params: &CheckParams) -> Result<CheckRun, MjError> {
    let model = dual_panda()?;
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    // Still phase: 2 s without force; drift rate over the last second.
    *h.cycle.command_mut(RIGHT) = ArmCommand::teaching(&h.cycle.states()[RIGHT]);
    h.run(1.0)?;
    let p1 = h.cycle.states()[RIGHT].pos;
    h.run(1.0)?;
    let drift = (h.cycle.states()[RIGHT].pos - p1).norm() / 1.0;
    // Push phase.
    let before = h.cycle.states()[RIGHT].pos;
    h.set_ee_force(RIGHT, Vector3::new(params.teach_force_n, 0.0, 0.0));
    h.run(params.teach_push_s)?;
    h.set_ee_force(RIGHT, Vector3::zeros());
    let moved = (h.cycle.states()[RIGHT].pos - before).x;
    h.run(0.3)?;
    Ok(CheckRun::new(
        "teach",
        h.finish(),
        vec![
            CheckRow::at_most("teach_still_drift", drift, 0.001, "m/s"),
            CheckRow::at_least("teach_push_moves", moved, 0.01, "m"),
        ],
    ))
}

/// regulation: eq. 15 measured on the arm. The policy's σ sets β (eq. 15) and the arm is
/// held with it under a static force F: at σ = σ_th (β = 1) it yields F / K̂, at the σ that
/// gives β = ½ twice as much, and at σ = 1 (β = 0) it is as free as in teaching mode.
pub fn regulation(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let model = dual_panda()?;
    let th = params.sigma_threshold;
    let f = params.compliance_force_n;
    let mut runs = Vec::new();
    // σ for β = ½ by eq. 15: 1 − σ = ½ (1 − σ_th).
    for (name, sigma) in [
        ("regulation_threshold", th),
        ("regulation_half", 1.0 - 0.5 * (1.0 - th)),
    ] {
        let beta = regulation_factor(sigma, th);
        let mut h = Harness::new(&model, params)?;
        h.run(0.1)?;
        let k_sat = params.impedance().limits.linear.max_stiffness().min(
            h.cycle
                .command(RIGHT)
                .stiffness_linear
                .symmetric_eigenvalues()
                .max(),
        );
        h.cycle.command_mut(RIGHT).beta = beta;
        h.run(0.5)?;
        let start = h.cycle.states()[RIGHT].pos;
        h.set_ee_force(RIGHT, Vector3::new(0.0, 0.0, f));
        h.run(3.0)?;
        let moved = (h.cycle.states()[RIGHT].pos - start).norm();
        // The displacement a spring of stiffness β K̂ gives under F (eq. 15 then Hooke).
        let expected = f / (beta * k_sat);
        let rel = (moved - expected).abs() / expected;
        runs.push(CheckRun::new(
            name,
            h.finish(),
            vec![
                // Joint friction (0.15–0.65 Nm) resists part of the push: allow 15 %.
                CheckRow::at_most(&format!("{name}_compliance_relative_error"), rel, 0.15, "1"),
            ],
        ));
    }
    // σ = 1: β = 0, no stiffness: the teaching check's push moves the arm as freely.
    let mut h = Harness::new(&model, params)?;
    h.run(0.1)?;
    h.cycle.command_mut(RIGHT).beta = regulation_factor(1.0, th);
    h.run(0.5)?;
    let before = h.cycle.states()[RIGHT].pos;
    h.set_ee_force(RIGHT, Vector3::new(params.teach_force_n, 0.0, 0.0));
    h.run(params.teach_push_s)?;
    h.set_ee_force(RIGHT, Vector3::zeros());
    let moved = (h.cycle.states()[RIGHT].pos - before).x;
    h.run(0.3)?;
    runs.push(CheckRun::new(
        "regulation_sigma_one",
        h.finish(),
        vec![CheckRow::at_least(
            "regulation_sigma_one_push_moves",
            moved,
            0.01,
            "m",
        )],
    ));
    Ok(runs)
}

/// coupling: both arms hold a relative offset; the left one is dragged 5 cm by a hand. With
/// K_c the right one follows (relative error ≤ 1 cm in steady state); with K_c = 0 it stays.
pub fn coupling(params: &CheckParams) -> Result<Vec<CheckRun>, MjError> {
    let model = dual_panda()?;
    let mut runs = Vec::new();
    for (name, k_c) in [
        ("coupling_on", params.coupling().stiffness),
        ("coupling_off", 0.0),
    ] {
        let mut p = params.clone();
        p.controller.coupling_stiffness_n_per_m = k_c;
        let mut h = Harness::new(&model, &p)?;
        for i in 0..2 {
            h.cycle.command_mut(i).stiffness_linear =
                Matrix3::identity() * p.coupling_arm_stiffness_n_per_m;
        }
        let desired = h.cycle.command(1).goal_pos - h.cycle.command(0).goal_pos;
        h.cycle.set_coupling(Some(CouplingCommand {
            desired_rel: desired,
            beta: 1.0,
        }));
        h.run(0.2)?;
        let start = [h.cycle.states()[0].pos, h.cycle.states()[1].pos];
        let target = start[0] + Vector3::new(p.coupling_push_m, 0.0, 0.0);
        // The hand: a stiff spring–damper to a point 5 cm ahead, bounded at 50 N as a person.
        let n = (4.0 / model.timestep()) as usize;
        for _ in 0..n {
            let s = &h.cycle.states()[0];
            let pull = (target - s.pos) * 3000.0 - s.twist.fixed_rows::<3>(0) * 80.0;
            let pull = if pull.norm() > 50.0 {
                pull * (50.0 / pull.norm())
            } else {
                pull
            };
            h.set_ee_force(0, pull);
            h.run(model.timestep())?;
        }
        let l = h.cycle.states()[0].pos;
        let r = h.cycle.states()[1].pos;
        let pushed = (l - start[0]).norm();
        let rel_err = ((r - l) - desired).norm();
        let follower = (r - start[1]).norm();
        let rows = if k_c > 0.0 {
            vec![
                CheckRow::at_least(
                    "coupling_on_leader_pushed",
                    pushed,
                    0.9 * p.coupling_push_m,
                    "m",
                ),
                CheckRow::at_most("coupling_on_relative_error", rel_err, 0.01, "m"),
            ]
        } else {
            vec![
                CheckRow::at_least(
                    "coupling_off_leader_pushed",
                    pushed,
                    0.9 * p.coupling_push_m,
                    "m",
                ),
                CheckRow::at_most("coupling_off_follower_moved", follower, 0.005, "m"),
            ]
        };
        runs.push(CheckRun::new(name, h.finish(), rows));
    }
    Ok(runs)
}
