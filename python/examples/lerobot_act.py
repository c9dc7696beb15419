"""SIMPLe and a learned policy on the same task and judge, through lerobot (run inside a lerobot
venv with simple_bimanual and the plugin installed; scripts/lerobot-eval-demo does it all):

1. SIMPLe, with a crate_sync study's corrected policy (its correction round's recording),
   runs EPISODES episodes of SimpleBimanual/CrateSync-v0 (seeds 0, 1, ...); lerobot's own
   dataset writer records them (state only: observation.state, observation.environment_state,
   action, at 30 fps).
2. `lerobot-train` trains ACT on them on the CPU for STEPS steps (offline, no pretrained
   backbone).
3. `lerobot-eval` runs the checkpoint in CrateSync-v0 through the plugin
   (--env.type=simple_bimanual) for a few episodes, judged by the task's judge.

Usage: python lerobot_act.py POLICY_CSV OUT_DIR [--episodes 6] [--steps 2000] [--eval-episodes 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import simple_bimanual as sb

TASK = "CrateSync-v0"
LENGTH = 600  # policy steps: 20 s at 30 Hz (the study's executions last about 12 s)


def names(prefix_fields):
    return [f"{arm}_{f}" for arm in ("left", "right") for f in prefix_fields]


def collect(policy_csv: Path, root: Path, episodes: int) -> list[dict]:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    arm = ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "gripper_m"]
    features = {
        "observation.state": {"dtype": "float32", "shape": (16,), "names": names(arm)},
        "observation.environment_state": {
            "dtype": "float32", "shape": (7,),
            "names": ["object_x_m", "object_y_m", "object_z_m", "object_qw", "object_qx", "object_qy", "object_qz"],
        },
        "action": {"dtype": "float32", "shape": (16,), "names": names(arm)},
    }
    ds = LeRobotDataset.create("local/simple_bimanual_crate_sync", fps=30, features=features, root=root,
                               robot_type="bimanual_panda", use_videos=False)
    env = gym.make(f"SimpleBimanual/{TASK}", max_steps=LENGTH)
    simple = sb.SimplePolicyAdapter(env, sb.load_demo(policy_csv))
    instruction = env.unwrapped.task_description
    outcomes = []
    for seed in range(episodes):
        # From the home poses, as lerobot-eval starts an episode.
        obs, _ = env.reset(seed=seed)
        simple.reset()
        done = False
        while not done:
            action = simple(obs)
            ds.add_frame({
                "observation.state": obs["agent_pos"].astype(np.float32),
                "observation.environment_state": obs["environment_state"].astype(np.float32),
                "action": action.astype(np.float32),
                "task": instruction,
            })
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        ds.save_episode()
        outcomes.append({"seed": seed, "is_success": info["is_success"], "error_m": info["error_m"], "failures": info["failures"]})
        print(f"SIMPLe episode {seed}: success {info['is_success']}, error {info['error_m']:.4f} m {info['failures']}", flush=True)
    ds.finalize()
    return outcomes


def run(cmd: list[str], log: Path) -> None:
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.time()
    with open(log, "w") as f:
        # One thread: on a shared two-core machine torch's thread pool only contends.
        env = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=env)
    print(f"  ({time.time() - t0:.0f} s, log {log})", flush=True)
    if r.returncode != 0:
        sys.stdout.write(log.read_text()[-4000:])
        raise SystemExit(f"{cmd[0]} failed ({r.returncode})")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("policy_csv", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--episodes", type=int, default=6)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--eval-episodes", type=int, default=3)
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    bin_dir = Path(sys.executable).parent
    record = a.out / "simple_episodes.json"
    if (a.out / "dataset").exists() and record.exists():  # collected by an earlier run
        simple = json.loads(record.read_text())
    else:
        simple = collect(a.policy_csv, a.out / "dataset", a.episodes)
        record.write_text(json.dumps(simple))
    run([str(bin_dir / "lerobot-train"), "--policy.type=act", "--dataset.repo_id=local/simple_bimanual_crate_sync",
         f"--dataset.root={a.out / 'dataset'}", f"--steps={a.steps}", "--batch_size=16", "--policy.device=cpu",
         "--wandb.enable=false", "--policy.push_to_hub=false", "--policy.pretrained_backbone_weights=null",
         "--policy.chunk_size=20", "--policy.n_action_steps=20", "--num_workers=0", f"--save_freq={a.steps}",
         # A small ACT (0.3 M parameters instead of 40 M), so that it trains on two CPU cores in
         # minutes: no images, so no vision backbone; no VAE.
         "--policy.dim_model=64", "--policy.n_heads=4", "--policy.dim_feedforward=256",
         "--policy.n_encoder_layers=2", "--policy.n_decoder_layers=1", "--policy.use_vae=false",
         f"--output_dir={a.out / 'train'}", "--seed=0"], a.out / "train.log")
    ckpt = a.out / "train" / "checkpoints" / "last" / "pretrained_model"
    run([str(bin_dir / "lerobot-eval"), f"--policy.path={ckpt}", "--env.type=simple_bimanual", f"--env.task={TASK}",
         f"--env.episode_length={LENGTH}", f"--eval.n_episodes={a.eval_episodes}", "--eval.batch_size=1",
         "--policy.device=cpu", f"--output_dir={a.out / 'eval'}", "--seed=100"], a.out / "eval.log")
    info = json.loads((a.out / "eval" / "eval_info.json").read_text())
    overall = info.get("overall", info.get("aggregated", {}))
    per_episode = info.get("per_episode") or []
    print("lerobot-eval overall:", json.dumps({k: overall[k] for k in ("pc_success", "avg_sum_reward", "n_episodes", "eval_s") if k in overall}))
    for ep in per_episode:
        print("  episode", json.dumps(ep))
    print("SIMPLe on the same task and judge (the training episodes):",
          f"{sum(o['is_success'] for o in simple)} of {len(simple)} succeed")


if __name__ == "__main__":
    main()
