"""Diagnoses of a benchmark model on its own training frames (run inside the lerobot venv).

``release``: where a learned policy's hand lets go and lifts, against the person's. At each
opening of a gripper in a demonstration (its commanded width crossing the environment's grasp
threshold, `execution.grasp_below_m`, 0.07 m by default, upwards), the model is fed the
demonstration's own observations (teacher forcing: no error of its own accumulates) and its
first predicted action is read at every frame around the opening. The person opens and only
then lifts; a model that commands the lift before its gripper command has crossed the
threshold carries the object up with it, and lets it fall when the gripper finally opens
(the judge's ``dropped``)::

    python -m simple_bimanual.diagnose release --unit WORK/train/act/Handover-v0/default/n50/s0 [--csv OUT]

One row per opening: the episode, the arm, the frame the person's command crosses the
threshold, the frames from it to the person's lift (the hand 2 cm above where it let go) and
to the model's gripper crossing and lift, all teacher-forced.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import tomllib
from pathlib import Path
# A hand counts as lifted this far above where it let go (the judge's LIFTED_M), m.
LIFT_M = 0.02
# The frames read before and after each opening.
BEFORE, AFTER = 30, 45
# Per arm: the action's gripper entry and its z (the environments' layout).
ARMS = {"left": (7, 2), "right": (15, 10)}


def first(seq, start, test):
    """The first index k >= start with test(seq[k]), or None."""
    for k in range(start, len(seq)):
        if test(seq[k]):
            return k
    return None


def grasp_threshold_m(task: str) -> float | None:
    """The width below which `task`'s environment closes a gripper, m (its gripper rule,
    `execution.grasp_below_m`); None if its grippers follow the width (no binary grasp)."""
    from . import _core

    execution = tomllib.loads(_core.config_toml("env", task))["execution"]
    return execution["grasp_below_m"] if execution.get("binary_grasp") else None


def release(unit: Path, threshold_m: float) -> list[dict]:
    import numpy as np
    import pandas as pd
    import torch
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    model = unit / "train" / "checkpoints" / "last" / "pretrained_model"
    kind = json.loads((model / "config.json").read_text())["type"]
    policy = get_policy_class(kind).from_pretrained(str(model))
    policy.eval()
    pre, post = make_pre_post_processors(policy.config, pretrained_path=str(model))
    episodes = json.loads((unit / "done.json").read_text())["episodes"]
    frames = pd.concat([pd.read_parquet(f) for f in sorted((unit / "dataset" / "data").rglob("*.parquet"))])
    rows = []
    for ep in episodes:
        e = frames[frames.episode_index == ep].reset_index(drop=True)
        act = np.stack(e["action"].to_numpy())
        state = np.stack(e["observation.state"].to_numpy())
        env = np.stack(e["observation.environment_state"].to_numpy())
        for arm, (g, z) in ARMS.items():
            for k0 in [k for k in range(1, len(act)) if act[k - 1, g] < threshold_m <= act[k, g]]:
                lo, hi = max(0, k0 - BEFORE), min(len(act), k0 + AFTER)
                predicted = []
                for k in range(lo, hi):
                    policy.reset()
                    batch = pre({"observation.state": torch.tensor(state[k], dtype=torch.float32)[None],
                                 "observation.environment_state": torch.tensor(env[k], dtype=torch.float32)[None],
                                 "task": [""]})
                    with torch.no_grad():
                        a = post(policy.select_action(batch)).numpy()[0]
                    predicted.append(a)
                predicted = np.asarray(predicted)
                z_let_go = act[k0, z]
                demo_lift = first(act[:, z], k0, lambda v: v >= z_let_go + LIFT_M)
                model_open = first(predicted[:, g], 0, lambda v: v >= threshold_m)
                model_lift = first(predicted[:, z], 0, lambda v: v >= z_let_go + LIFT_M)
                rel = lambda k: None if k is None else k + lo - k0  # noqa: E731
                rows.append({
                    "episode": ep, "arm": arm, "opening_frame": k0,
                    "person_lift_frames": None if demo_lift is None else demo_lift - k0,
                    "model_opens_frames": rel(model_open), "model_lifts_frames": rel(model_lift),
                })
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m simple_bimanual.diagnose", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("release", help="the model's let-go and lift around each opening, teacher-forced")
    r.add_argument("--unit", type=Path, required=True, help="a finished training unit's folder")
    r.add_argument("--csv", type=Path, help="also write the rows here")
    a = ap.parse_args(argv)
    if not (a.unit / "done.json").exists():
        print(f"diagnose: {a.unit} is not a finished training unit (no done.json)", file=sys.stderr)
        return 2
    task = json.loads((a.unit / "done.json").read_text())["params"]["task"]
    threshold = grasp_threshold_m(task)
    if threshold is None:
        print(f"diagnose: {task}'s grippers have no grasp threshold (execution.binary_grasp is false)",
              file=sys.stderr)
        return 2
    rows = release(a.unit, threshold)
    if not rows:
        print("diagnose: no gripper opening in the unit's demonstrations", file=sys.stderr)
        return 2
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)

    def stat(key):
        v = sorted(r[key] for r in rows if r[key] is not None)
        return f"median {v[len(v) // 2]:+d} frames (range {v[0]:+d} to {v[-1]:+d}, {len(v)} of {len(rows)})" if v else "never"

    early = sum(1 for r in rows if r["model_lifts_frames"] is not None and
                (r["model_opens_frames"] is None or r["model_lifts_frames"] < r["model_opens_frames"]))
    print(f"{len(rows)} openings in {len({r['episode'] for r in rows})} demonstrations (frames at 30 Hz from the person's opening):")
    print(f"  the person lifts:          {stat('person_lift_frames')}")
    print(f"  the model's gripper opens: {stat('model_opens_frames')}")
    print(f"  the model lifts:           {stat('model_lifts_frames')}")
    print(f"  the model lifts before its gripper opens at {early} of {len(rows)} openings")
    return 0


if __name__ == "__main__":
    sys.exit(main())
