"""A plain numpy version of the `rollouts` program (`experiment::rollouts`), for the speed ratio.

Same work as `rollouts --demo DEMO --out OUT` apart from the figure: 200 rollouts of 200 steps
for each of the variants pose_time, pose_only and time_only from the demonstration's start; per
rollout the final error, the path error (RMS distance of the positions to the nearest
demonstration sample) and convergence (final error within 5 % of the demonstration's extent);
per step the mean and standard deviation over the rollouts; and summary.csv, steps.csv and
rollouts.csv written into OUT.

One step, as in the Rust code: cost_i = |x - p_i|/lambda_x (pose), min(|t_i - t_b|/lambda_t,
cap) (time), or their sum; the least-cost node i (ties to the lowest index) gives the label
min(i + 1, n - 1), the goal is its position and t_b <- its time; the attractor is
x + sat(goal - x, 0.1), and x <- attractor + N(0, 0.01^2). The noise comes from numpy's
generator, so the numbers differ from the Rust run's, not their statistics.

Usage: ablation_numpy.py DEMO.csv OUT_DIR   (DEMO has columns t,x,y)
"""
import csv
import os
import sys

import numpy as np

VARIANTS = [("pose_time", True, True), ("pose_only", True, False), ("time_only", False, True)]


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    p = np.array([[float(r["x"]), float(r["y"])] for r in rows])
    return t, p


def rollout(t, p, use_pose, use_time, rng, steps, lam_x=0.05, lam_t=0.05, cap=2.0, noise=0.01, max_step=0.1):
    n = len(t)
    x = p[0].copy()
    tb = t[0]
    path = np.empty((steps + 1, 2))
    path[0] = x
    for k in range(steps):
        cost = np.zeros(n)
        if use_pose:
            cost = cost + np.linalg.norm(p - x, axis=1) / lam_x
        if use_time:
            cost = cost + np.minimum(np.abs(t - tb) / lam_t, cap)
        i = int(np.argmin(cost))
        label = min(i + 1, n - 1)
        tb = t[label]
        d = p[label] - x
        norm = np.linalg.norm(d)
        if norm > max_step:
            d = d * (max_step / norm)
        x = x + d + noise * rng.standard_normal(2)
        path[k + 1] = x
    return path


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    t, p = load(sys.argv[1])
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    rollouts, steps = 200, 200
    tolerance = 0.05 * (p.max(axis=0) - p.min(axis=0)).max()
    summary, per_step, per_rollout = [], [], []
    for seed, (name, use_pose, use_time) in enumerate(VARIANTS):
        rng = np.random.default_rng(seed)
        paths = np.array([rollout(t, p, use_pose, use_time, rng, steps) for _ in range(rollouts)])
        final_err = np.linalg.norm(paths[:, -1] - p[-1], axis=1)
        # Squared distance of every position to every sample, then the nearest one's.
        d2 = ((paths[:, :, None, :] - p[None, None, :, :]) ** 2).sum(axis=3).min(axis=2)
        path_err = np.sqrt(d2.mean(axis=1))
        converged = final_err <= tolerance
        summary.append([name, rollouts, steps, final_err.mean(), final_err.max(),
                        np.sqrt((path_err ** 2).mean()), converged.mean()])
        mean, std = paths.mean(axis=0), paths.std(axis=0)
        per_step += [[name, k, *mean[k], *std[k]] for k in range(steps + 1)]
        per_rollout += [[name, r, final_err[r], path_err[r], str(converged[r]).lower()]
                        for r in range(rollouts)]
    for file, header, rows in [
        ("summary.csv", "variant,rollouts,steps,final_err_mean,final_err_max,path_rmse,converged_fraction", summary),
        ("steps.csv", "variant,step,mean_x,mean_y,std_x,std_y", per_step),
        ("rollouts.csv", "variant,rollout,final_err,path_err,converged", per_rollout),
    ]:
        with open(os.path.join(out, file), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header.split(","))
            w.writerows(rows)
    for row in summary:
        print(f"{row[0]:<10} converged {100 * row[6]:6.1f} %  final error mean {row[3]:.4f} max {row[4]:.4f}  path rmse {row[5]:.4f}")


if __name__ == "__main__":
    main()
