//! Which features a dataset of SIMPLe runs has, and their values from the resampled
//! episodes ([`Resampled`]), left arm then right (ALOHA's order), world frame, SI units:
//!
//! - `observation.state`: per arm the tool pose (x, y, z, qw, qx, qy, qz) and the gripper
//!   opening (only if an arm of the dataset has a gripper), or with `--state joints` the
//!   seven joint angles and the gripper;
//! - `action`: what the arm was asked to do next. In autonomous runs, the commanded
//!   attractor (its position and orientation, and the commanded gripper); in teaching and
//!   correction runs, which no policy drove, the next frame's state (the last frame its own),
//!   which is the GGP's own label rule (node i's label is sample i + 1). With `--state
//!   joints`, always the next frame's joints and gripper (the ALOHA convention);
//! - `observation.environment_state`: the followed object's pose, if every episode follows
//!   one;
//! - SIMPLe's internals under `simple.`, which lerobot's policies skip: joint angles (or, with
//!   `--state joints`, the tool pose and the attractor), the stiffness, σ, β, the time
//!   belief, whether a policy drove the arm, the external force;
//! - `next.done`, true on an episode's last frame.
//!
//! Values a frame lacks (σ of an arm being taught, a gripper of a plate) are 0, never null,
//! with `simple.policy_active` telling which σ, β and time beliefs are real.

use super::episode::{ArmFrame, Resampled};
use crate::io::lerobot::{Column, Values};
use crate::robot::Side;

/// What `observation.state` and `action` hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StateProfile {
    /// The tool pose and gripper per arm (what SIMPLe learns).
    Pose,
    /// The joint angles and gripper per arm.
    Joints,
}

/// Where an episode's `action` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionRule {
    /// The commanded attractor (an autonomous run).
    Attractor,
    /// The next frame's state (a demonstration or a correction; `--state joints`).
    NextFrame,
}

/// The features present in a dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// The state profile.
    pub state: StateProfile,
    /// Whether state and action have a gripper entry per arm.
    pub gripper: bool,
    /// Whether every episode follows an object (`observation.environment_state`).
    pub object: bool,
}

impl Layout {
    /// The layout of `episodes`.
    pub fn of(episodes: &[&Resampled], state: StateProfile) -> Layout {
        Layout {
            state,
            gripper: episodes
                .iter()
                .any(|e| e.arms.iter().flatten().any(|a| a.gripper_m.is_some())),
            object: !episodes.is_empty() && episodes.iter().all(|e| e.object.is_some()),
        }
    }
}

/// The names of a pose (per arm x, y, z, quaternion, optionally the gripper) or joint vector.
fn names(profile: StateProfile, gripper: bool) -> Vec<String> {
    let mut out = Vec::new();
    for side in Side::BOTH {
        let s = side.name();
        match profile {
            StateProfile::Pose => {
                for c in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"] {
                    out.push(format!("{s}_{c}"));
                }
            }
            StateProfile::Joints => {
                for j in 1..=7 {
                    out.push(format!("{s}_joint{j}_rad"));
                }
            }
        }
        if gripper {
            out.push(format!("{s}_gripper_m"));
        }
    }
    out
}

/// An arm's pose entries: position, orientation and, if wanted, gripper.
fn pose(a: &ArmFrame, gripper: bool, out: &mut Vec<f32>) {
    out.extend(a.pos.iter().chain(&a.quat).map(|&v| v as f32));
    if gripper {
        out.push(a.gripper_m.unwrap_or(0.0) as f32);
    }
}

/// An arm's joint entries and, if wanted, gripper.
fn joints(a: &ArmFrame, gripper: bool, out: &mut Vec<f32>) {
    out.extend(a.joints.iter().map(|&v| v as f32));
    if gripper {
        out.push(a.gripper_m.unwrap_or(0.0) as f32);
    }
}

/// The commanded attractor of an arm at a frame: its position, its orientation (the next
/// frame's pose where it was not logged) and the commanded gripper (else the next frame's).
fn attractor(a: &ArmFrame, next: &ArmFrame, gripper: bool, out: &mut Vec<f32>) {
    let q = a
        .goal_quat
        .unwrap_or(crate::execution::log::same_hemisphere(next.quat, &a.quat));
    out.extend(a.goal.iter().chain(&q).map(|&v| v as f32));
    if gripper {
        let g = a.goal_gripper_m.or(next.gripper_m).unwrap_or(0.0);
        out.push(g as f32);
    }
}

fn column(key: &str, names: Vec<String>, values: Values) -> Column {
    Column {
        key: key.to_owned(),
        len: names.len(),
        names: Some(names),
        values,
    }
}

/// The names of a per-arm pair.
fn left_right() -> Vec<String> {
    Side::BOTH.iter().map(|s| s.name().to_owned()).collect()
}

/// The columns of `episodes` (each with its action rule), in order.
pub fn columns(episodes: &[(&Resampled, ActionRule)], layout: Layout) -> Vec<Column> {
    let g = layout.gripper;
    let (mut state, mut action, mut env, mut extra, mut extra2) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut k, mut sigma, mut beta, mut belief, mut force) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut active, mut done) = (Vec::new(), Vec::new());
    for (e, rule) in episodes {
        let n = e.arms.len();
        for (f, arms) in e.arms.iter().enumerate() {
            let next = &e.arms[(f + 1).min(n - 1)];
            for (i, a) in arms.iter().enumerate() {
                match layout.state {
                    StateProfile::Pose => {
                        pose(a, g, &mut state);
                        match rule {
                            ActionRule::Attractor => attractor(a, &next[i], g, &mut action),
                            ActionRule::NextFrame => {
                                let mut b = next[i];
                                b.quat = crate::execution::log::same_hemisphere(b.quat, &a.quat);
                                pose(&b, g, &mut action);
                            }
                        }
                        extra.extend(a.joints.iter().map(|&v| v as f32));
                    }
                    StateProfile::Joints => {
                        joints(a, g, &mut state);
                        joints(&next[i], g, &mut action);
                        pose(a, g, &mut extra);
                        attractor(a, &next[i], g, &mut extra2);
                    }
                }
                k.push(a.k_lin_n_per_m as f32);
                sigma.push(a.sigma.unwrap_or(0.0) as f32);
                beta.push(a.beta.unwrap_or(0.0) as f32);
                belief.push(a.time_belief_s.unwrap_or(0.0) as f32);
                force.push(a.f_ext_n as f32);
                active.push(a.sigma.is_some());
            }
            if let Some(objects) = e.object.as_ref().filter(|_| layout.object) {
                env.extend(objects[f].iter().map(|&v| v as f32));
            }
            done.push(f + 1 == n);
        }
    }
    let state_names = names(layout.state, g);
    let mut out = vec![
        column("observation.state", state_names.clone(), Values::F32(state)),
        column("action", state_names, Values::F32(action)),
    ];
    if layout.object {
        let n = [
            "object_x_m",
            "object_y_m",
            "object_z_m",
            "object_qw",
            "object_qx",
            "object_qy",
            "object_qz",
        ];
        let names = n.iter().map(|s| (*s).to_owned()).collect();
        out.push(column(
            "observation.environment_state",
            names,
            Values::F32(env),
        ));
    }
    match layout.state {
        StateProfile::Pose => out.push(column(
            "simple.joint_pos",
            names(StateProfile::Joints, false),
            Values::F32(extra),
        )),
        StateProfile::Joints => {
            out.push(column(
                "simple.ee_pose",
                names(StateProfile::Pose, g),
                Values::F32(extra),
            ));
            out.push(column(
                "simple.attractor",
                names(StateProfile::Pose, g),
                Values::F32(extra2),
            ));
        }
    }
    out.push(column(
        "simple.stiffness_n_per_m",
        left_right(),
        Values::F32(k),
    ));
    out.push(column("simple.sigma", left_right(), Values::F32(sigma)));
    out.push(column("simple.beta", left_right(), Values::F32(beta)));
    out.push(column(
        "simple.time_belief_s",
        left_right(),
        Values::F32(belief),
    ));
    out.push(column(
        "simple.policy_active",
        left_right(),
        Values::Bool(active),
    ));
    out.push(column("simple.f_ext_n", left_right(), Values::F32(force)));
    out.push(Column {
        key: "next.done".to_owned(),
        names: None,
        len: 1,
        values: Values::Bool(done),
    });
    out
}
