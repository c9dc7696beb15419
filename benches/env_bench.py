"""Environment steps per second, side by side in one run (scripts/bench-env runs this):

* rust:   the same steps inside Rust (`env.step_many`: the library's `Episode::step`, no Python
          between steps), the co-simulation's own speed;
* python: the Gymnasium environment, one `env.step(action)` call per step (argument checks,
          the numpy observation and the info dict each step);
* numpy:  a plain-Python environment on PyPI's `mujoco` and numpy running the same law in the
          same scene (benches/env_numpy.py).

The repetitions of the three are interleaved so that the machine's load hits each alike; the
medians and their ratios are printed.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import simple_bimanual as sb

sys.path.insert(0, str(Path(__file__).resolve().parent))


def actions_for(env, steps: int) -> np.ndarray:
    """A fixed action sequence: each hand moves on a 3 cm circle around its home pose."""
    home = env.unwrapped.home()
    out = np.repeat(home[None, :], steps, axis=0)
    phase = np.linspace(0, 2 * np.pi, steps)
    for k in (0, 8):
        out[:, k + 1] += 0.03 * np.sin(phase)
        out[:, k + 2] += 0.03 * (1 - np.cos(phase))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="CrateSync-v0")
    p.add_argument("--steps", type=int, default=300, help="policy steps per repetition (30 Hz)")
    p.add_argument("--numpy-steps", type=int, default=30, help="policy steps per repetition of the numpy env")
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args()

    env = gym.make(f"SimpleBimanual/{args.task}").unwrapped
    acts = actions_for(env, args.steps)
    try:
        import mujoco
        from env_numpy import NumpyDualArmEnv
    except ImportError as e:  # the Rust and Python rows still mean something
        mujoco = None
        print(f"numpy env: skipped ({e})")
    times = {"rust": [], "python": [], "numpy": []}
    cycles_per_step = None
    removed = []
    for r in range(args.repeats):
        env.reset(seed=0)
        t0 = time.perf_counter()
        info = env.step_many(acts)
        times["rust"].append((time.perf_counter() - t0) / args.steps)
        rust_final = env._core.agent_pos().copy()
        env.reset(seed=0)
        t0 = time.perf_counter()
        for a in acts:
            obs, *_ = env.step(a)
        times["python"].append((time.perf_counter() - t0) / args.steps)
        # The two ways run the same steps: the same final bytes.
        assert obs["agent_pos"].tobytes() == rust_final.tobytes()
        if cycles_per_step is None:
            cycles_per_step = info["t_s"] / args.steps * 1000.0
        if mujoco is not None:
            np_env = NumpyDualArmEnv(mujoco, env.scene_xml(), coupled=args.task == "CrateSync-v0")
            removed = np_env.removed
            t0 = time.perf_counter()
            for a in acts[: args.numpy_steps]:
                np_env.step(a)
            times["numpy"].append((time.perf_counter() - t0) / args.numpy_steps)

    med = {k: statistics.median(v) for k, v in times.items() if v}
    print(f"task {args.task}: {args.steps} policy steps of {cycles_per_step:.2f} control cycles (1 kHz) each, {args.repeats} repetitions, interleaved")
    print(f"MuJoCo: simple_bimanual {sb.mujoco_version()} (Debian 2.2.2)" + (f", PyPI mujoco {mujoco.__version__} for the numpy env" if mujoco else ""))
    if removed:
        print(f"  (the numpy env's scene: our MJCF without {', '.join(removed)}, which MuJoCo {mujoco.__version__} no longer accepts)")
    print(f"{'':8} {'median ms/step':>15} {'steps/s':>10} {'min':>8} {'max':>8}")
    for k, v in times.items():
        if v:
            print(f"{k:8} {1e3 * med[k]:15.3f} {1 / med[k]:10.1f} {1e3 * min(v):8.3f} {1e3 * max(v):8.3f}")
    overhead = med["python"] / med["rust"] - 1
    print(f"Python boundary overhead (python / rust - 1): {100 * overhead:+.2f} % (target <= 5 %)")
    if "numpy" in med:
        print(f"rust vs numpy env: {med['numpy'] / med['rust']:.1f}x faster; python env vs numpy env: {med['numpy'] / med['python']:.1f}x faster")


if __name__ == "__main__":
    main()
