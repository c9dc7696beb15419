"""Loads a dataset written by `simple export lerobot` with the real lerobot and checks it.

Run by scripts/lerobot-roundtrip inside its lerobot venv, offline (HF_HUB_OFFLINE=1):

    python scripts/lerobot_roundtrip.py DATASET_DIR [--source RUN_DIR]... [--backend pyav]

Checks, with each video backend asked for (pyav and torchcodec by default):
  * LeRobotDatasetMetadata and LeRobotDataset load the local folder (no Hub);
  * len(ds) is info.json's total_frames, and each episode's frames are where the episodes
    table says;
  * every non-video value lerobot returns equals the one in the Parquet file (float32, read
    back with pyarrow), at the first, second, middle and last frame and on both sides of
    every episode boundary;
  * item["task"] is the episode's task text (a missing pandas index gives the integer 0);
  * timestamps are frame_index / fps;
  * decoded frames are (3, H, W) in [0, 1], and both backends decode the same frame;
  * with --source (the run folders, in episode order): observation.state's positions
    equal the run's logged execution-phase rows at every frame that falls on a logged
    instant (an independent check of the resampling);
  * delta_timestamps action chunks pad at an episode's end (action_is_pad, the padded
    entries repeating the last frame), and an image history pads at an episode's start;
  * a DataLoader batch has the expected shapes;
  * meta.stats has q01/q99 per entry and per-channel image means of shape (3, 1, 1).
Prints one line per check and exits 1 on the first failure.
"""

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import torch

try:  # lerobot >= 0.4
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
except ImportError:  # pragma: no cover
    print("roundtrip: this lerobot has no lerobot.datasets.lerobot_dataset", file=sys.stderr)
    raise

REPO = "local/simple_bimanual"


def ok(what):
    print(f"roundtrip: ok   {what}", flush=True)


def fail(what):
    print(f"roundtrip: FAIL {what}", flush=True)
    sys.exit(1)


def check(cond, what):
    if cond:
        ok(what)
    else:
        fail(what)


def table(root):
    """Every data file's rows, in order."""
    files = sorted((root / "data").glob("*/*.parquet"))
    return pa.concat_tables([pq.read_table(f) for f in files])


def logged_positions(run_dir, arm):
    """The execution-phase rows of one arm: (t_s, [x, y, z])."""
    out = []
    with open(Path(run_dir) / "trajectory.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["arm"] == arm and r["phase"] == "execute":
                out.append((float(r["t_s"]), [float(r[k]) for k in ("x_m", "y_m", "z_m")]))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root", type=Path)
    ap.add_argument("--source", action="append", default=[])
    ap.add_argument("--backend", action="append", default=[])
    args = ap.parse_args()
    root = args.root.resolve()
    backends = args.backend or ["pyav", "torchcodec"]
    info = json.loads((root / "meta/info.json").read_text())
    ours = json.loads((root / "meta/simple_bimanual.json").read_text())
    fps = info["fps"]
    video_keys = [k for k, f in info["features"].items() if f["dtype"] == "video"]
    plain = [k for k, f in info["features"].items() if f["dtype"] != "video"]
    t = table(root)
    check(set(t.column_names) == set(plain), "Parquet columns are info.json's non-video features")
    import lerobot

    print(f"roundtrip: lerobot {lerobot.__version__}, torch {torch.__version__}, python "
          f"{sys.version.split()[0]}", flush=True)
    meta = LeRobotDatasetMetadata(REPO, root=root)
    check(meta.total_frames == info["total_frames"] and meta.total_episodes == info["total_episodes"],
          f"metadata loads: {meta.total_episodes} episodes, {meta.total_frames} frames, {fps} fps")
    lengths = [e["length"] for e in ours["episodes"]]
    starts = np.cumsum([0] + lengths[:-1])
    decoded = {}
    for backend in backends if video_keys else ["pyav"]:
        ds = LeRobotDataset(REPO, root=root, video_backend=backend)
        check(len(ds) == info["total_frames"], f"[{backend}] LeRobotDataset loads, len {len(ds)}")
        probe = {0, 1, len(ds) // 2, len(ds) - 1}
        for s in starts[1:]:
            probe |= {int(s) - 1, int(s)}
        for i in sorted(probe):
            item = ds[i]
            for k in plain:
                want = t.column(k)[i].as_py()
                got = item[k]
                want = np.asarray(want, dtype=got.numpy().dtype).reshape(got.shape)
                if not np.array_equal(got.numpy(), want):
                    fail(f"[{backend}] frame {i}: {k} = {got} but the file has {want}")
            e = int(item["episode_index"])
            if item["task"] != ours["episodes"][e]["task"]:
                fail(f"[{backend}] frame {i}: task {item['task']!r}, expected {ours['episodes'][e]['task']!r}")
            if float(item["timestamp"]) != np.float32(int(item["frame_index"]) / fps):
                fail(f"[{backend}] frame {i}: timestamp {item['timestamp']} is not frame_index / fps")
            for v in video_keys:
                img = item[v]
                h, w = info["features"][v]["shape"][:2]
                if tuple(img.shape) != (3, h, w) or img.min() < 0 or img.max() > 1:
                    fail(f"[{backend}] frame {i}: {v} has shape {tuple(img.shape)}, range "
                         f"[{img.min()}, {img.max()}]")
                decoded.setdefault((v, i), []).append(img)
        ok(f"[{backend}] frames {sorted(probe)}: every value equals the file's, task is the "
           f"text, timestamp = frame_index / fps" + (", images (3, H, W) in [0, 1]" if video_keys else ""))
    for (v, i), imgs in decoded.items():
        if len(imgs) > 1 and float((imgs[0] - imgs[1]).abs().max()) > 2.5 / 255:
            fail(f"{v} frame {i}: the backends decode different images")
    if len(backends) > 1 and decoded:
        ok("both backends decode the same frames")

    if args.source:
        check(len(args.source) == len(lengths), "one source run per episode")
        worst, compared = 0.0, 0
        for e, run in enumerate(args.source):
            ep = ours["episodes"][e]
            t0 = ep["t_first_s"]
            for a, arm in enumerate(["left", "right"]):
                rows = logged_positions(run, arm)
                per_arm = len(info["features"]["observation.state"]["names"]) // 2
                for k in range(lengths[e]):
                    tk = t0 + k / fps
                    near = [p for (ts, p) in rows if abs(ts - tk) < 1e-6]
                    if not near:
                        continue
                    state = t.column("observation.state")[int(starts[e]) + k].as_py()
                    got = state[a * per_arm: a * per_arm + 3]
                    worst = max(worst, max(abs(g - np.float32(w)) for g, w in zip(got, near[0])))
                    compared += 1
        check(compared > 0 and worst <= 1e-6,
              f"observation.state positions equal the runs' logged rows at {compared} arm-frames "
              f"(largest difference {worst:.1e} m)")

    # Action chunks (ACT) and image histories: padded at the episode's edges.
    chunk = 10
    deltas = {"action": [k / fps for k in range(chunk)]}
    for v in video_keys:
        deltas[v] = [-1 / fps, 0.0]
    ds = LeRobotDataset(REPO, root=root, video_backend=backends[0], delta_timestamps=deltas)
    end = int(starts[1]) - 1 if len(starts) > 1 else len(ds) - 1
    item = ds[end]
    pad = item["action_is_pad"].tolist()
    d = len(info["features"]["action"]["names"])
    check(tuple(item["action"].shape) == (chunk, d) and pad == [False] + [True] * (chunk - 1)
          and torch.equal(item["action"][1], item["action"][0]),
          f"delta_timestamps: an action chunk at episode 0's last frame is ({chunk}, {d}), "
          f"padded after it with that frame's action")
    mid = max(0, end - chunk)
    check(not ds[mid]["action_is_pad"].any().item(), "... and not padded inside the episode")
    for v in video_keys:
        first = ds[int(starts[1]) if len(starts) > 1 else 0]
        check(first[f"{v}_is_pad"].tolist() == [True, False] and tuple(first[v].shape)[0] == 2,
              f"... an image history of {v} pads before an episode's first frame")
    loader = torch.utils.data.DataLoader(
        LeRobotDataset(REPO, root=root, video_backend=backends[0]), batch_size=4, shuffle=True,
        num_workers=0, generator=torch.Generator().manual_seed(0))
    batch = next(iter(loader))
    shapes = {k: tuple(v.shape) for k, v in batch.items() if hasattr(v, "shape")}
    check(shapes["observation.state"] == (4, d) and len(batch["task"]) == 4
          and all(shapes[v][0] == 4 and shapes[v][1] == 3 for v in video_keys),
          f"a DataLoader batch: {shapes['observation.state']} states"
          + "".join(f", {shapes[v]} {v}" for v in video_keys))
    st = meta.stats
    check(tuple(np.asarray(st["observation.state"]["q01"]).shape) == (d,)
          and tuple(np.asarray(st["action"]["q99"]).shape) == (d,)
          and all(tuple(np.asarray(st[v]["mean"]).shape) == (3, 1, 1) for v in video_keys),
          "meta.stats: q01/q99 per entry, image means (3, 1, 1)")
    print("roundtrip: all checks passed", flush=True)


if __name__ == "__main__":
    main()
