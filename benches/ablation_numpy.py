"""A plain numpy version of the 200 x 200 rollout ablation (`experiment::rollouts`), for the speed ratio.

Same algorithm: per step, cost_i = |x - p_i|/lambda_x (+ min(|t_i - t_b|/lambda_t, cap) with the
time belief), the least-cost node's label is the goal, t_b <- the goal's time, the attractor is
x + sat(goal - x, 0.1), and x <- attractor + N(0, 0.01^2). Prints the median wall time per variant
in seconds as `variant seconds`.
"""
import csv
import sys
import time

import numpy as np


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    p = np.array([[float(r["x"]), float(r["y"])] for r in rows])
    return t, p


def ablation(t, p, with_time, rollouts=200, steps=200, lam_x=0.05, lam_t=0.05, cap=2.0, noise=0.01, max_step=0.1, seed=0):
    rng = np.random.default_rng(seed)
    n = len(t)
    for _ in range(rollouts):
        x = p[0].copy()
        tb = t[0]
        for _ in range(steps):
            cost = np.linalg.norm(p - x, axis=1) / lam_x
            if with_time:
                cost = cost + np.minimum(np.abs(t - tb) / lam_t, cap)
            i = int(np.argmin(cost))
            label = min(i + 1, n - 1)
            tb = t[label]
            d = p[label] - x
            norm = np.linalg.norm(d)
            if norm > max_step:
                d = d * (max_step / norm)
            x = x + d + noise * rng.standard_normal(2)


def main():
    t, p = load(sys.argv[1] if len(sys.argv) > 1 else "results/rollouts/demo.csv")
    for name, with_time in [("pose_time", True), ("pose_only", False)]:
        times = []
        for _ in range(3):
            start = time.perf_counter()
            ablation(t, p, with_time)
            times.append(time.perf_counter() - start)
        print(name, sorted(times)[1])


if __name__ == "__main__":
    main()
