//! What a dataset says about itself beyond lerobot's metadata: `meta/simple_bimanual.json`
//! (per episode its source run, kind, task, time span, log rate, action rule, verdict and the
//! run's whole manifest; the conventions of frames, units, quaternion signs and sampling;
//! what wrote it), which lerobot ignores, and a short dataset card `README.md` for the Hub.

use std::path::Path;

use super::features::{ActionRule, Layout, StateProfile};
use super::prepare::{ExportOptions, Prepared};
use crate::io::lerobot::Dataset;
use crate::io::write_atomic;

/// The verdict in a run's manifest (`config.verdict`, or `parameters.verdict`), if any.
pub fn verdict(manifest: &serde_json::Value) -> Option<&serde_json::Value> {
    ["config", "parameters"]
        .iter()
        .map(|k| &manifest[k]["verdict"])
        .find(|v| v.is_object())
}

/// The conventions every episode follows.
fn conventions(opts: &ExportOptions) -> serde_json::Value {
    serde_json::json!({
        "frame": "the scenes' world frame: origin on the table top midway between the arm \
                  bases, x forward, z up, the right arm on +y",
        "units": "SI: m, rad, s, N, N/m",
        "arm_order": "left, then right (ALOHA's order)",
        "quaternions": "w, x, y, z; sign-continuous within an episode: frame 0 as logged, \
                        each later one negated where q_k · q_(k-1) < 0; the action's in the \
                        hemisphere of the same frame's state",
        "sampling": format!(
            "frame k is simulation time t_first_s + k / {} of the run's execution phase (the \
             approach to the start pose is dropped); positions, forces, stiffness, gripper \
             openings and joint angles are interpolated linearly between logged rows, \
             quaternions by the normalised blend on the short arc; sigma, beta, the time \
             belief, policy_active and the commanded gripper come from the last row at or \
             before it. Runs logged below the frame rate are refused.",
            opts.fps
        ),
        "timestamp": "frame_index / fps as float32",
        "action": {
            "attractor": "the commanded attractor: position, orientation and commanded \
                          gripper (autonomous runs)",
            "next_frame": "the next frame's state, the last frame its own (teaching and \
                           correction runs, and every episode with --state joints)",
        },
        "missing_values": "sigma, beta and the time belief of an arm no policy drives are 0 \
                           with simple.policy_active false; the gripper of an arm without \
                           one is 0",
    })
}

/// Writes `meta/simple_bimanual.json` and `README.md` into `dir`.
pub(super) fn write(
    dir: &Path,
    p: &Prepared,
    opts: &ExportOptions,
    ds: &Dataset,
    layout: Layout,
) -> Result<(), crate::io::IoError> {
    let episodes: Vec<serde_json::Value> = p
        .sources
        .iter()
        .zip(&p.episodes)
        .enumerate()
        .map(|(n, (s, (e, rule)))| {
            serde_json::json!({
                "episode_index": n,
                "source": s.source,
                "kind": s.kind.name(),
                "task": s.task,
                "length": e.times.len(),
                "t_first_s": e.times.first(),
                "t_last_s": e.times.last(),
                "log_rate_hz": e.log_rate_hz,
                "action": rule,
                "verdict": verdict(&s.manifest),
                "manifest": s.manifest,
            })
        })
        .collect();
    let json = serde_json::json!({
        "written_by": {
            "program": "simple-bimanual",
            "crate_version": env!("CARGO_PKG_VERSION"),
            "git_revision": crate::io::git_revision(),
            "mujoco_version": crate::mujoco::library_version(),
        },
        "fps": opts.fps,
        "state": opts.state,
        "gripper_entries": layout.gripper,
        "environment_state": layout.object,
        "cameras": opts.cameras,
        "conventions": conventions(opts),
        "episodes": episodes,
    });
    write_atomic(
        &dir.join("meta/simple_bimanual.json"),
        crate::io::json::to_pretty(&json).as_bytes(),
    )?;
    write_atomic(&dir.join("README.md"), card(p, opts, ds, layout).as_bytes())
}

/// The dataset card.
fn card(p: &Prepared, opts: &ExportOptions, ds: &Dataset, layout: Layout) -> String {
    let mut kinds: Vec<(&str, usize)> = Vec::new();
    for s in &p.sources {
        match kinds.iter_mut().find(|(k, _)| *k == s.kind.name()) {
            Some((_, n)) => *n += 1,
            None => kinds.push((s.kind.name(), 1)),
        }
    }
    let judged: Vec<bool> = p
        .sources
        .iter()
        .filter_map(|s| verdict(&s.manifest)?["success"].as_bool())
        .collect();
    let kinds = kinds
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect::<Vec<_>>()
        .join(", ");
    let tasks = ds
        .tasks
        .iter()
        .map(|t| format!("\"{t}\""))
        .collect::<Vec<_>>()
        .join("; ");
    let per_arm = if layout.gripper { 8 } else { 7 };
    let state = match opts.state {
        StateProfile::Pose => format!(
            "per arm x, y, z (m), qw, qx, qy, qz{}: the tool pose",
            if layout.gripper {
                ", gripper opening (m)"
            } else {
                ""
            }
        ),
        StateProfile::Joints => format!(
            "per arm the seven joint angles (rad){}",
            if layout.gripper {
                " and the gripper opening (m)"
            } else {
                ""
            }
        ),
    };
    let action = if p.episodes.iter().all(|(_, r)| *r == ActionRule::NextFrame) {
        "the next frame's state"
    } else {
        "the commanded attractor in autonomous runs, the next frame's state in teaching and \
         correction runs"
    };
    let mut rows = vec![
        format!("| `observation.state` | {} | {state} |", 2 * per_arm),
        format!("| `action` | {} | {action} |", 2 * per_arm),
    ];
    if layout.object {
        rows.push("| `observation.environment_state` | 7 | the object's pose |".to_owned());
    }
    for cam in &opts.cameras {
        rows.push(format!(
            "| `observation.images.{cam}` | {}×{}×3 | H.264 video, one frame per row |",
            opts.height, opts.width
        ));
    }
    rows.push(
        "| `simple.*` | 2–16 | SIMPLe's internals (joint angles or poses, stiffness, σ, β, \
         time belief, policy active, external force), skipped by lerobot's policies |"
            .to_owned(),
    );
    let success = if judged.is_empty() {
        String::new()
    } else {
        format!(
            " {} of {} judged runs succeeded as the simulated person judged them.",
            judged.iter().filter(|s| **s).count(),
            judged.len()
        )
    };
    format!(
        "---\nlicense: mit\ntask_categories:\n- robotics\ntags:\n- LeRobot\n- SIMPLe\n- \
         bimanual\n- simulation\nconfigs:\n- config_name: default\n  data_files: \
         data/*/*.parquet\n---\n\n# SIMPLe on two simulated Panda arms (LeRobotDataset \
         v3.0)\n\n{} episodes ({kinds}), {} frames at {} fps, written by `simple export \
         lerobot` (simple-bimanual {}, git {}): SIMPLe (Safe Interactive Movement Primitives \
         Learning, Franzese et al.) in MuJoCo 2.2.2 with a simulated teacher. Simulated \
         data, not human or real-robot data.{success}\n\nTasks: {tasks}.\n\n| feature | \
         shape | what |\n|---|---|---|\n{}\n\nWorld frame, SI units, quaternions w, x, y, z \
         and sign-continuous within each episode; `meta/simple_bimanual.json` holds each \
         episode's source run, manifest and verdict and the sampling rules.\n\n```python\n\
         from lerobot.datasets.lerobot_dataset import LeRobotDataset\nds = \
         LeRobotDataset(\"local/simple_bimanual\", root=\"PATH/TO/THIS/FOLDER\")\n```\n\n\
         Read by lerobot 0.4.0 to 0.6.1 (format v3.0); set `HF_HUB_OFFLINE=1` for a local \
         folder.\n",
        ds.episodes.len(),
        ds.total_frames(),
        ds.fps,
        env!("CARGO_PKG_VERSION"),
        crate::io::git_revision(),
        rows.join("\n"),
    )
}
