"""The benchmark (issue 31): SIMPLe beside lerobot's ACT and Diffusion Policy on the same
environments, starts, judge and episode length, measured against the person's time.

Run inside the lerobot venv that has simple_bimanual and both lerobot plugins installed
(``scripts/benchmark`` makes it and calls this)::

    python -m simple_bimanual.benchmark run    [--grid FILE] [--work DIR] [--shard K/N] [--stage S]
    python -m simple_bimanual.benchmark report [--grid FILE] [--work DIR] [--out results/benchmark]
    python -m simple_bimanual.benchmark plan   [--grid FILE]
    python -m simple_bimanual.benchmark import [--grid FILE] [--work DIR] [--from results/benchmark]

``import`` rebuilds a work folder's records from a committed report (a new machine has the
repository, not the work folder of the machine that ran the grid): the evaluations, trainings,
own-start checks and demonstrations' costs it holds count as done, without their models.

The grid (``experiments/benchmark/default.toml``) becomes units of work, each with its own
folder under WORK; a unit is done when its ``done.json`` exists (written last, atomically), so
a killed run resumes where it stopped and shards (``--shard K/N``: every N-th unit from the
K-th) can run on separate machines; runners started side by side on one machine share the
grid (each unit is claimed with a lock file holding the runner's pid). A unit whose inputs are
not done yet is left for a later pass. The units, in the order the issue gives (so that a partial grid still answers):

1. ``simple/<task>/<spread>``: the task's study (``simple run``) at the spread, whose trials
   give SIMPLe's policies and the person's time for each; and the pipeline check: SIMPLe's
   final policy of crate_sync's trial 0 (known to succeed) and, as its control, the same
   trial's uncorrected demonstration (known to fail on the higher crate), both through
   ``lerobot-eval``;
2. ``demos/<task>/<spread>``: the person's demonstrations (``simple run bench_demos``);
3. ``train/<policy>/<task>/<spread>/n<N>/s<seed>``: ``lerobot-train`` on N demonstrations drawn
   by the seed, normalisation statistics from those N only (the environment state mapped,
   each standard deviation floored at ``STD_FLOOR``);
4. ``eval/<method>/<task>/<spread>/...``: ``lerobot-eval`` on the paired episodes;
5. ``own/<policy>/<task>/<spread>/n<N>/s<seed>``: the models of the largest N on the starts of
   their own training demonstrations (the second pipeline check).

Stages: 1 the pipeline check, 2 ACT at the default spread on CrateSync-v0, 3 the same on
Handover-v0, 4 Diffusion Policy, 5 the wide spread, 6 CrateAsync-v0.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import json
import math
import os
import random
import shutil
import statistics
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

# Floor of every normalisation standard deviation (in the feature's unit: m, or a unit
# quaternion's component): a dimension that is constant over N demonstrations (the gripper
# entry of a plate, a quaternion component of a crate that never turns) is otherwise divided
# by ~1e-8 at evaluation. 1 cm is below every tolerance of the tasks' judges.
STD_FLOOR = 0.01

STUDY_OF_TASK = {"CrateSync-v0": "crate_sync", "Handover-v0": "handover", "CrateAsync-v0": "crate_async"}

# The learned policies' configurations: small enough to train on two CPU cores, state only.
# ACT: 256 wide, 2 encoder and 1 decoder layers, no VAE; ACT's own chunk, 100 steps (3.3 s)
# predicted and executed open loop (lerobot's default; ACT's paper, Zhao et al. 2023, Table
# II: 1 % at chunk 1, 44 % at chunk 100). The grid of 2026-12-23 ran chunk 10 and failed its
# own training starts (0/50): its plates stopped at the crate's sides, where the person's
# demonstrations hold still for ~7 s and a state-only policy with a 0.33 s chunk cannot tell
# when to go on; a chunk of 100 passed that pause on the pilot (N = 1, one own start). The
# learning rate is 1e-4 rather than lerobot's 1e-5: the grid trains 2000 steps, 2 % of
# lerobot's default 100 000 for which 1e-5 is set; on the pilot 1e-4 took the loss from 0.143
# to 0.092 in the same steps. Both were fixed on the training starts, before any evaluation
# of this configuration.
# Diffusion: U-Net down_dims (64, 128, 256), 2 observation steps, horizon 16, 8 actions
# executed, DDIM with 10 inference steps.
POLICY_ARGS = {
    "act": [
        "--policy.type=act", "--policy.dim_model=256", "--policy.n_heads=8", "--policy.dim_feedforward=1024",
        "--policy.n_encoder_layers=2", "--policy.n_decoder_layers=1", "--policy.chunk_size=100",
        "--policy.n_action_steps=100", "--policy.use_vae=false", "--policy.pretrained_backbone_weights=null",
        "--policy.optimizer_lr=1e-4",
    ],
    "diffusion": [
        "--policy.type=diffusion", "--policy.down_dims=[64,128,256]", "--policy.n_obs_steps=2",
        "--policy.horizon=16", "--policy.n_action_steps=8", "--policy.noise_scheduler_type=DDIM",
        "--policy.num_inference_steps=10", "--policy.pretrained_backbone_weights=null",
    ],
}
# Each policy's normalisation of its inputs and actions (lerobot's `normalization_mapping`), from
# the statistics of its N training episodes (`write_subset_stats`). The environment state is
# mapped for both: lerobot leaves a feature of type ENV unnormalised unless it is named here.
# ACT regresses its actions in standard units (MEAN_STD, lerobot's default for it). Diffusion
# Policy clips every denoised sample to [-1, 1] (lerobot's `clip_sample`, on by default), so its
# actions are MIN_MAX, lerobot's default for it: under MEAN_STD, 29 % of the CrateSync N = 50
# training actions' entries lay outside the clip. Its first model at 10 000 steps (seed 0;
# 2026-12-24) was trained and evaluated that way: plates commanded about 0.14 m short of the
# crate in x and 0.09 m below it, 0/50 on its own training starts. A pipeline defect, not a
# result; `clipped_fraction` checks it for every training unit.
MEAN_STD_THROUGHOUT = {"VISUAL": "MEAN_STD", "STATE": "MEAN_STD", "ENV": "MEAN_STD", "ACTION": "MEAN_STD"}
NORMALISATION = {
    "act": MEAN_STD_THROUGHOUT,
    "diffusion": {"VISUAL": "MEAN_STD", "STATE": "MIN_MAX", "ENV": "MIN_MAX", "ACTION": "MIN_MAX"},
}
# The mapping of the training units whose record does not name one (all before 2026-12-24).
UNRECORDED_NORMALISATION = MEAN_STD_THROUGHOUT
# Policies that clip their normalised action samples to [-CLIP, CLIP] (lerobot's diffusion
# `clip_sample_range`, default 1.0).
ACTION_CLIP = {"diffusion": 1.0}


@dataclass
class Unit:
    id: str
    kind: str
    stage: int
    params: dict
    needs: list[str] = field(default_factory=list)


def load_grid(path: Path) -> dict:
    with open(path, "rb") as f:
        g = tomllib.load(f)
    for key in ("tasks", "spreads", "demos", "learned", "simple", "eval"):
        if key not in g:
            raise SystemExit(f"{path}: the grid lacks [{key}]")
    return g


def _each(g: dict, section: str, key: str, name: str) -> int:
    """The grid's `section.key` for `name`: one number for all, or a table by name."""
    v = g[section][key]
    if isinstance(v, dict):
        if name not in v:
            raise SystemExit(f"the grid's {section}.{key} has no entry for {name}")
        v = v[name]
    return int(v)


def episode_length(g: dict, task: str) -> int:
    """The evaluation's episode length for `task`, policy steps at 30 Hz (`eval.episode_length`)."""
    return _each(g, "eval", "episode_length", task)


def training_steps(g: dict, policy: str, task: str) -> int:
    """The optimiser steps every model of `policy` on `task` trains for, at any N and seed
    (`learned.steps`: one number for all, a table by policy, and within it a number for all
    tasks or a table that must name every task)."""
    v = g["learned"]["steps"]
    if isinstance(v, dict):
        if policy not in v:
            raise SystemExit(f"the grid's learned.steps has no entry for {policy}")
        v = v[policy]
    if isinstance(v, dict):
        if task not in v:
            raise SystemExit(f"the grid's learned.steps.{policy} has no entry for {task}")
        v = v[task]
    return int(v)


def budgets_text(g: dict) -> str:
    """The training budgets in words, per policy (and per task where they differ)."""
    out = []
    for pol in g["learned"]["policies"]:
        per = {t: training_steps(g, pol, t) for t in g["tasks"]}
        if len(set(per.values())) == 1:
            out.append(f"{pol} {next(iter(per.values()))} steps")
        else:
            out.append(f"{pol} " + ", ".join(f"{n} steps on {t}" for t, n in per.items()))
    return "; ".join(out)


def units(g: dict) -> list[Unit]:
    """Every unit of the grid, in the order they run."""
    out: list[Unit] = []
    seen: set[str] = set()

    def add(u: Unit) -> None:
        if u.id not in seen:
            seen.add(u.id)
            out.append(u)

    def simple_block(task: str, spread: str, stage: int) -> None:
        sid = f"simple/{task}/{spread}"
        add(Unit(sid, "simple_study", stage, {"task": task, "spread": spread}))
        for t in g["simple"]["trials"]:
            add(Unit(f"eval/simple/{task}/{spread}/t{t}", "eval_simple", stage,
                     {"task": task, "spread": spread, "trial": t, "which": "final"}, [sid]))

    def learned_block(policy: str, task: str, spread: str, stage: int) -> None:
        did = f"demos/{task}/{spread}"
        add(Unit(did, "demos", stage, {"task": task, "spread": spread}))
        # Seed by seed, every N in each (so that a grid stopped part-way has whole curves, the
        # largest N among them), the largest first: its model also gives the second pipeline
        # check, evaluated on the starts of its own training demonstrations (a policy that
        # cannot redo what it was shown fails for a pipeline or capacity reason, not for
        # generalisation).
        n_max = max(g["learned"]["n_demos"])
        for s in g["learned"]["seeds"]:
            for n in sorted(g["learned"]["n_demos"], reverse=True):
                key = f"{policy}/{task}/{spread}/n{n}/s{s}"
                ps = {"policy": policy, "task": task, "spread": spread, "n": n, "seed": s}
                add(Unit(f"train/{key}", "train", stage, ps, [did]))
                add(Unit(f"eval/{key}", "eval_learned", stage, ps, [f"train/{key}"]))
                if n == n_max:
                    add(Unit(f"own/{key}", "own_starts", stage, ps, [f"train/{key}", did]))

    tasks = g["tasks"]
    first = "CrateSync-v0"
    # 1: the pipeline check.
    add(Unit(f"simple/{first}/default", "simple_study", 1, {"task": first, "spread": "default"}))
    for which in ("final", "uncorrected"):
        add(Unit(f"pipeline/{which}", "eval_simple", 1,
                 {"task": first, "spread": "default", "trial": 0, "which": which}, [f"simple/{first}/default"]))
    policies = g["learned"]["policies"]
    main_tasks = [t for t in tasks if t != "CrateAsync-v0"]
    # 2, 3: ACT at the default spread (with SIMPLe's column of the same cells).
    for stage, task in ((2, main_tasks[0]), (3, main_tasks[1] if len(main_tasks) > 1 else None)):
        if task is None:
            continue
        simple_block(task, "default", stage)
        if "act" in policies:
            learned_block("act", task, "default", stage)
    # 4: Diffusion Policy at the default spread.
    for task in main_tasks:
        for p in policies:
            if p != "act":
                learned_block(p, task, "default", 4)
    # 5: the wide spread.
    for spread in g["spreads"]:
        if spread == "default":
            continue
        for task in main_tasks:
            simple_block(task, spread, 5)
            for p in policies:
                learned_block(p, task, spread, 5)
    # 6: CrateAsync-v0.
    if "CrateAsync-v0" in tasks:
        for spread in g["spreads"]:
            simple_block("CrateAsync-v0", spread, 6)
            for p in policies:
                learned_block(p, "CrateAsync-v0", spread, 6)
    return out


# --- running -----------------------------------------------------------------------------


def training_episodes(seed: int, n: int, kept: int) -> list[int]:
    """Which N of the `kept` demonstrations training seed `seed` trains on (each seed redraws them)."""
    return sorted(random.Random(f"benchmark/{seed}/{n}").sample(range(kept), n))


def write_done(d: Path, record: dict) -> None:
    """A unit's done.json, written last and atomically (the unit is done when it exists)."""
    tmp = d / "done.json.tmp"
    tmp.write_text(json.dumps(record, indent=1, sort_keys=True))
    os.replace(tmp, d / "done.json")


class Runner:
    def __init__(self, g: dict, work: Path, simple_bin: Path, jobs: int):
        self.g, self.work, self.simple, self.jobs = g, work, simple_bin, jobs
        self.bin = Path(sys.executable).parent

    def dir(self, uid: str) -> Path:
        return self.work / uid

    def done(self, uid: str) -> bool:
        f = self.dir(uid) / "done.json"
        if not f.exists():
            return False
        if uid.startswith("train/"):
            # A model trained to another budget than the grid's is not this grid's unit.
            policy, task = uid.split("/")[1:3]
            rec = json.loads(f.read_text())
            steps = training_steps(self.g, policy, task)
            if rec.get("steps") is not None and rec["steps"] != steps:
                raise SystemExit(f"{self.dir(uid)} was trained for {rec['steps']} steps, the grid says "
                                 f"{steps}: move it (and what was evaluated from it) away")
            # Units trained before the record named its normalisation used MEAN_STD throughout.
            mapping = rec.get("normalization_mapping", UNRECORDED_NORMALISATION)
            if mapping != NORMALISATION[policy]:
                raise SystemExit(f"{self.dir(uid)} was trained with normalisation {mapping}, the benchmark "
                                 f"uses {NORMALISATION[policy]}: move it (and what was evaluated from it) away")
        return True

    def claim(self, uid: str) -> bool:
        """Takes the unit for this process (a lock file holding its pid), so that runners
        started side by side on one machine share the grid; a lock whose process is gone is
        taken over."""
        d = self.dir(uid)
        d.mkdir(parents=True, exist_ok=True)
        lock = d / "running.pid"
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(lock.read_text().strip() or "0")
                    os.kill(pid, 0)
                    return False
                except (ValueError, ProcessLookupError, FileNotFoundError):
                    lock.unlink(missing_ok=True)
                    continue
                except PermissionError:
                    return False
            with os.fdopen(fd, "w") as f:
                f.write(str(os.getpid()))
            return True
        return False

    def release(self, uid: str) -> None:
        (self.dir(uid) / "running.pid").unlink(missing_ok=True)

    def finish(self, uid: str, record: dict) -> None:
        write_done(self.dir(uid), record)

    def imported(self, uid: str) -> bool:
        """Whether the unit's record was rebuilt from a report (`import_report`), without its files."""
        f = self.dir(uid) / "done.json"
        return f.exists() and IMPORTED in json.loads(f.read_text())

    def redo_imported(self, dep: Unit) -> None:
        """Runs again an imported unit whose files another unit needs: a set of demonstrations
        or a SIMPLe study, which the simulated person gives again bit for bit, so the redone
        demonstrations' cost must equal the imported one (else the imported trainings were not
        trained on these demonstrations, and the imported record is put back). An imported
        training is not redone: its evaluations were of the model that was not kept."""
        d = self.dir(dep.id)
        if dep.kind == "train":
            raise RuntimeError(f"{dep.id} was imported from a report, without its model: move its done.json "
                               "(and those of the units evaluated from it) away to train it again")
        record = (d / "done.json").read_text()
        before = (d / "study" / "cost.csv").read_text() if dep.kind == "demos" else None
        if (d / "study").exists():
            shutil.rmtree(d / "study")
        print(f"{dep.id}: imported without its files, run again", flush=True)
        self.run(dep)
        if before is not None and (d / "study" / "cost.csv").read_text() != before:
            (d / "done.json").write_text(record)
            raise RuntimeError(f"{dep.id}: the person's demonstrations run again differ from the imported ones "
                               f"(study/cost.csv): the imported trainings were not trained on them")

    def sets(self, spread: str) -> list[str]:
        """The environment's settings at `spread` (each task's defaults are its study's)."""
        return list(self.g["spreads"][spread])

    def run_cmd(self, cmd: list[str], log: Path, env_extra: dict | None = None) -> tuple[float, float]:
        """Runs `cmd` with its output in `log`; its wall and CPU seconds (user + system of the
        command's own processes)."""
        env = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               **(env_extra or {})}
        t0 = time.time()
        c0 = os.times()
        with open(log, "w") as f:
            f.write("$ " + " ".join(cmd) + "\n")
            f.flush()
            r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=env)
        if r.returncode != 0:
            tail = log.read_text()[-3000:]
            raise RuntimeError(f"{cmd[0]} failed ({r.returncode}); the end of {log}:\n{tail}")
        c1 = os.times()
        cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        return time.time() - t0, cpu

    # Each kind of unit.

    def simple_study(self, u: Unit) -> dict:
        d = self.dir(u.id)
        study = STUDY_OF_TASK[u.params["task"]]
        out = d / "study"
        cmd = [str(self.simple), "run", study, "--out", str(out), "--jobs", str(self.jobs), "--set", "video.enabled=false"]
        if self.g["simple"].get("quick", False):
            cmd.append("--quick")
        for s in self.sets(u.params["spread"]):
            cmd += ["--set", s]
        secs, _ = self.run_cmd(cmd, d / "run.log")
        return {"wall_s": secs}

    def final_policy(self, task: str, spread: str, trial: int, which: str) -> Path:
        tdir = self.dir(f"simple/{task}/{spread}") / "study" / f"trial_{trial}"
        if which == "uncorrected":
            demo = tdir / "demo_both.csv"
            if not demo.exists():
                raise RuntimeError(f"{tdir} has no two-arm demonstration demo_both.csv")
            return demo
        rounds = sorted(tdir.glob("correction_*.csv"), key=lambda p: int(p.name.split("_")[1]))
        if not rounds:
            raise RuntimeError(f"{tdir}: the trial has no correction round, so no two-arm recording")
        return rounds[-1]

    def person_time(self, task: str, spread: str, trial: int) -> dict:
        rows = list(csv.DictReader(open(self.dir(f"simple/{task}/{spread}") / "study" / "trials.csv")))
        r = next(r for r in rows if int(r["trial"]) == trial)
        return {"person_time_s": float(r["person_time_s"]), "hands_on_s": float(r["hands_on_s"]),
                "correction_rounds": int(r["correction_rounds"]), "capped": r["capped"] == "true"}

    def evaluate(self, d: Path, policy_path: Path, task: str, spread: str, seed: int | None = None,
                 episodes: int | None = None, keep: set[int] | None = None) -> list[dict]:
        """lerobot-eval of the policy on `episodes` episodes seeded `seed` + i (the grid's
        paired evaluation episodes unless told otherwise); the episodes whose seeds are in
        `keep` (all if None) are its rows and `episodes.csv`."""
        e = dict(self.g["eval"])
        if seed is not None:
            e["eval_seed"], e["episodes"] = seed, episodes
        out = d / "eval"
        if out.exists():
            shutil.rmtree(out)
        judge = d / "judge.jsonl"
        judge.unlink(missing_ok=True)
        cmd = [str(self.bin / "lerobot-eval"), f"--policy.path={policy_path}", "--env.type=simple_bimanual",
               f"--env.task={task}", f"--env.episode_length={episode_length(self.g, task)}",
               f"--env.sets={json.dumps(self.sets(spread))}", f"--eval.n_episodes={e['episodes']}",
               # lerobot-eval renders the first 10 episodes into videos (its recording mode, the
               # one way to turn that off, fails from the second batch on): rendered small.
               "--env.observation_width=64", "--env.observation_height=48",
               "--eval.batch_size=1", "--policy.device=cpu", f"--env.judge_log={judge}",
               f"--output_dir={out}", f"--seed={e['eval_seed']}"]
        self.run_cmd(cmd, d / "eval.log")
        rows = episode_rows(d, e["eval_seed"], e["episodes"], keep)
        shutil.rmtree(out / "videos", ignore_errors=True)
        return rows

    def eval_simple(self, u: Unit) -> dict:
        from lerobot_policy_simple_bimanual import make_checkpoint

        p = u.params
        d = self.dir(u.id)
        rec = self.final_policy(p["task"], p["spread"], p["trial"], p["which"])
        ck = make_checkpoint(rec, p["task"], d / "policy", self.sets(p["spread"]))
        rows = self.evaluate(d, ck, p["task"], p["spread"])
        return {"recording": rec.name, **tally(rows),
                **self.person_time(p["task"], p["spread"], p["trial"])}

    def demos(self, u: Unit) -> dict:
        p, dm = u.params, self.g["demos"]
        d = self.dir(u.id)
        out = d / "study"
        cmd = [str(self.simple), "run", "bench_demos", "--out", str(out), "--jobs", str(self.jobs),
               "--set", f"demos.task={p['task']}", "--set", f"demos.kept={dm['kept']}",
               "--set", f"demos.max_attempts={dm['max_attempts']}", "--set", f"demos.seed={dm['seed']}",
               "--set", f"env={json.dumps(self.sets(p['spread']))}"]
        secs, _ = self.run_cmd(cmd, d / "run.log")
        cost = list(csv.DictReader(open(out / "cost.csv")))
        return {"wall_s": secs, "kept": len(cost)}

    def train(self, u: Unit) -> dict:
        p, lr = u.params, self.g["learned"]
        d = self.dir(u.id)
        src = self.dir(f"demos/{p['task']}/{p['spread']}") / "study" / "dataset"
        kept = json.loads((src / "meta" / "info.json").read_text())["total_episodes"]
        if p["n"] > kept:
            raise RuntimeError(f"{src} holds {kept} demonstrations, fewer than N = {p['n']}")
        episodes = training_episodes(p["seed"], p["n"], kept)
        data = d / "dataset"
        if data.exists():
            shutil.rmtree(data)
        shutil.copytree(src, data)
        write_subset_stats(data, episodes)
        clipped = clipped_fraction(data, episodes, p["policy"])
        if clipped > 0.0:
            raise RuntimeError(f"{u.id}: {clipped:.1%} of the training actions lie outside the range "
                               f"{p['policy']} clips its samples to, under its normalisation")
        out = d / "train"
        if out.exists():
            shutil.rmtree(out)
        steps = training_steps(self.g, p["policy"], p["task"])
        cmd = [str(self.bin / "lerobot-train"), *POLICY_ARGS[p["policy"]],
               f"--dataset.repo_id=local/bench_{p['task']}", f"--dataset.root={data}",
               f"--dataset.episodes={json.dumps(episodes)}",
               f"--policy.normalization_mapping={json.dumps(NORMALISATION[p['policy']])}",
               f"--steps={steps}", f"--batch_size={lr['batch_size']}", f"--save_freq={steps}",
               "--policy.device=cpu", "--policy.push_to_hub=false", "--wandb.enable=false", "--num_workers=0",
               f"--seed={p['seed']}", f"--output_dir={out}"]
        secs, cpu = self.run_cmd(cmd, d / "train.log")
        params = count_parameters(self.checkpoint(u.id.removeprefix("train/")) / "model.safetensors")
        return {"episodes": episodes, "steps": steps, "train_s": secs, "train_cpu_s": round(cpu, 1),
                "parameters": params, "normalization_mapping": NORMALISATION[p["policy"]]}

    def checkpoint(self, key: str) -> Path:
        """The last (the only evaluated) checkpoint of training run `key`
        (`<policy>/<task>/<spread>/n<N>/s<seed>`)."""
        return self.dir(f"train/{key}") / "train" / "checkpoints" / "last" / "pretrained_model"

    def eval_learned(self, u: Unit) -> dict:
        p = u.params
        d = self.dir(u.id)
        key = u.id.removeprefix("eval/")
        rows = self.evaluate(d, self.checkpoint(key), p["task"], p["spread"])
        return tally(rows)

    def own_starts(self, u: Unit) -> dict:
        """The model of the most demonstrations on the starts of the demonstrations it was
        trained on: the attempts' episode seeds (bench_demos starts attempt k where the
        environment's reset(seed = base + k) puts the object), the failed attempts left out."""
        p = u.params
        d = self.dir(u.id)
        key = u.id.removeprefix("own/")
        train = json.loads((self.dir(f"train/{key}") / "done.json").read_text())
        attempts = list(csv.DictReader(open(self.dir(f"demos/{p['task']}/{p['spread']}") / "study" / "attempts.csv")))
        kept = {int(a["kept_episode"]): int(a["episode_seed"]) for a in attempts if a["kept_episode"] != ""}
        seeds = sorted(kept[e] for e in train["episodes"])
        base = int(attempts[0]["episode_seed"])
        if [int(a["episode_seed"]) for a in attempts] != list(range(base, base + len(attempts))):
            raise RuntimeError("the attempts' episode seeds are not consecutive from the first")
        rows = self.evaluate(d, self.checkpoint(key), p["task"], p["spread"], seed=base,
                             episodes=seeds[-1] - base + 1, keep=set(seeds))
        return tally(rows)

    def run(self, u: Unit) -> dict:
        self.dir(u.id).mkdir(parents=True, exist_ok=True)
        t0 = time.time()
        # The revision the unit starts from (a training runs for an hour, while commits land),
        # marked -dirty when the tree has uncommitted changes to tracked files.
        revision = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
        if revision and subprocess.run(["git", "diff", "--quiet", "HEAD"], capture_output=True).returncode != 0:
            revision += "-dirty"
        record = getattr(self, u.kind)(u)
        record.update({"unit": u.id, "kind": u.kind, "params": u.params, "unit_s": round(time.time() - t0, 1),
                       "git_revision": revision or None})
        self.finish(u.id, record)
        return record


def write_subset_stats(root: Path, episodes: list[int]) -> None:
    """Rewrites meta/stats.json from the frames of `episodes` only, each standard deviation
    floored at STD_FLOOR (lerobot reads the normalisation from that file, over the whole
    dataset otherwise)."""
    import numpy as np
    import pyarrow.parquet as pq

    tables = [pq.read_table(f) for f in sorted((root / "data").rglob("*.parquet"))]
    import pyarrow as pa

    t = pa.concat_tables(tables)
    ep = np.asarray(t.column("episode_index").to_pylist())
    keep = np.isin(ep, episodes)
    stats = json.loads((root / "meta" / "stats.json").read_text())
    for key in ("observation.state", "observation.environment_state", "action"):
        x = np.asarray(t.column(key).to_pylist(), dtype=np.float64)[keep]
        std = np.maximum(x.std(axis=0), STD_FLOOR)
        lo, hi = x.min(axis=0), x.max(axis=0)
        mid = (lo + hi) / 2
        half = np.maximum((hi - lo) / 2, STD_FLOOR)
        stats[key] = {
            "min": (mid - half).tolist(), "max": (mid + half).tolist(), "mean": x.mean(axis=0).tolist(),
            "std": std.tolist(), "count": [int(keep.sum())],
            **{f"q{q:02d}": np.quantile(x, q / 100, axis=0).tolist() for q in (1, 10, 50, 90, 99)},
        }
    (root / "meta" / "stats.json").write_text(json.dumps(stats, indent=1))


def normalised(x, stats: dict, mode: str):
    """`x` in the units lerobot's normaliser gives it under `mode` (MEAN_STD or MIN_MAX to
    [-1, 1]) with the statistics `stats` of one feature."""
    import numpy as np

    if mode == "MEAN_STD":
        return (x - np.asarray(stats["mean"])) / np.asarray(stats["std"])
    if mode == "MIN_MAX":
        lo, hi = np.asarray(stats["min"]), np.asarray(stats["max"])
        return 2.0 * (x - lo) / (hi - lo) - 1.0
    raise ValueError(f"normalisation {mode!r} is not one the benchmark uses")


def clipped_fraction(root: Path, episodes: list[int], policy: str) -> float:
    """The fraction of the entries of `policy`'s training actions (the frames of `episodes` in
    dataset `root`, normalised by its meta/stats.json) that lie outside the range the policy
    clips its samples to, and so could never be produced; 0 for a policy that does not clip."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    clip = ACTION_CLIP.get(policy)
    if clip is None:
        return 0.0
    stats = json.loads((root / "meta" / "stats.json").read_text())["action"]
    t = pa.concat_tables([pq.read_table(f, columns=["episode_index", "action"])
                          for f in sorted((root / "data").rglob("*.parquet"))])
    keep = np.isin(np.asarray(t.column("episode_index").to_pylist()), episodes)
    x = np.asarray(t.column("action").to_pylist(), dtype=np.float64)[keep]
    z = normalised(x, stats, NORMALISATION[policy]["ACTION"])
    return float(np.mean(np.abs(z) > clip + 1e-9))


def count_parameters(path: Path) -> int:
    from safetensors import safe_open

    n = 0
    with safe_open(str(path), "pt") as f:
        for k in f.keys():
            n += math.prod(f.get_slice(k).get_shape())
    return n


# --- the report ----------------------------------------------------------------------------


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


EPISODE_FIELDS = ["episode", "episode_seed", "success", "lerobot_success", "failures", "error_m"]


def episode_rows(d: Path, eval_seed: int, episodes: int, keep: set[int] | None = None) -> list[dict]:
    """The episodes of unit folder `d`'s lerobot-eval run (`eval/eval_info.json`) with the
    judge's verdict at each episode's end (`judge.jsonl`, the environment's own log), the ones
    seeded in `keep` (all if None); written to `d/episodes.csv`.

    An episode succeeds when the task's judge says so at its end, as in the studies.
    `lerobot-eval`'s own flag (`lerobot_success`) is whether the judge would have passed it at
    any step (it reduces the per-step flags with `any`): kept beside it, never used for a rate.
    A verdict that is missing, or a success that lerobot-eval did not see (a lost flag), is a
    pipeline fault and raises."""
    info = json.loads((d / "eval" / "eval_info.json").read_text())
    flags = info["per_task"][0]["metrics"]["successes"]
    if len(flags) != episodes:
        raise RuntimeError(f"lerobot-eval gave {len(flags)} episodes, not {episodes}")
    judge = d / "judge.jsonl"
    verdicts = {}
    for line in judge.read_text().splitlines() if judge.exists() else []:
        v = json.loads(line)
        verdicts.setdefault(v["episode_seed"], v)
    rows = []
    for i, flag in enumerate(flags):
        seed = eval_seed + i
        v = verdicts.get(seed)
        if v is None:
            raise RuntimeError(f"{d}: episode seed {seed} has no verdict in {judge.name}")
        if v["success"] and not flag:
            raise RuntimeError(f"{d}: episode seed {seed} succeeds at its end, but lerobot-eval saw no success")
        if keep is None or seed in keep:
            rows.append({"episode": i, "episode_seed": seed, "success": bool(v["success"]),
                         "lerobot_success": bool(flag), "failures": v["failures"], "error_m": f"{v['error_m']:.4f}"})
    with open(d / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=EPISODE_FIELDS)
        w.writeheader()
        w.writerows(rows)
    return rows


def tally(rows: list[dict]) -> dict:
    """A unit's record of its episodes: successes at the end, episodes, lerobot-eval's count."""
    return {"successes": sum(r["success"] for r in rows), "episodes": len(rows),
            "lerobot_successes": sum(r["lerobot_success"] for r in rows)}


def read_episodes(path: Path) -> list[dict]:
    """A unit's episodes.csv with its flags as booleans."""
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        r["success"] = r["success"].lower() == "true"
        r["lerobot_success"] = r["lerobot_success"].lower() == "true"
    return rows


def rescore(g: dict, work: Path) -> str:
    """Brings the evaluations of a work folder from before the judge's log up to date: a done
    evaluation with the judge's log gets its episodes and successes from it again (success at
    the episode's end); one without it is marked to run again (its done.json kept aside as
    done.before-rescore.json)."""
    again, rescored = [], []
    for u in units(g):
        d = work / u.id
        f = d / "done.json"
        if not u.kind.startswith("eval") and u.kind != "own_starts" or not f.exists():
            continue
        rec = json.loads(f.read_text())
        old = list(csv.DictReader(open(d / "episodes.csv")))
        if "lerobot_success" in (old[0] if old else {}):
            continue
        if not (d / "judge.jsonl").exists() or not (d / "eval" / "eval_info.json").exists():
            f.rename(d / "done.before-rescore.json")
            again.append(u.id)
            continue
        info = json.loads((d / "eval" / "eval_info.json").read_text())
        n = len(info["per_task"][0]["metrics"]["successes"])
        base = int(old[0]["episode_seed"]) - int(old[0]["episode"])
        rows = episode_rows(d, base, n, {int(r["episode_seed"]) for r in old})
        rec.update(tally(rows))
        f.write_text(json.dumps(rec, indent=1, sort_keys=True))
        rescored.append(f"{u.id}: {rec['successes']}/{len(rows)} at the end ({rec['lerobot_successes']} by lerobot-eval)")
    return "\n".join([*rescored, *(f"{x}: no judge's log, to run again" for x in again)]) or "nothing to rescore"


IMPORTED = "imported"


class Busy(Exception):
    """An imported unit that another runner is running again."""


def import_report(g: dict, report_dir: Path, work: Path) -> str:
    """Rebuilds, in `work`, the records of the units a committed report holds (its
    `manifest.json` `units_done`), from its CSVs: each evaluation's episodes, each training's
    budget and cost, each own-start check, each set of demonstrations' cost. Models, datasets
    and logs are not in a report, so an imported unit is marked ``imported`` in its done.json:
    `report` reads it as any other, and the runner redoes an imported set of demonstrations or
    SIMPLe study before a unit needs its files (the person is deterministic: the redone cost must
    equal the imported one), and stops at an evaluation that needs an imported model. A unit
    already done in `work` is left as it is."""
    manifest = json.loads((report_dir / "manifest.json").read_text())
    mark = {"from": str(report_dir), "git_revision": manifest.get("git_revision")}
    by_id = {u.id: u for u in units(g)}
    wanted = [uid for uid in manifest["units_done"] if uid in by_id]
    unknown = [uid for uid in manifest["units_done"] if uid not in by_id]

    def eval_uid(r: dict) -> str:
        m, t, sp = r["method"], r["task"], r["spread"]
        if m.startswith("simple_"):
            return f"pipeline/{m.removeprefix('simple_')}"
        if m == "simple":
            return f"eval/simple/{t}/{sp}/t{r['seed']}"
        return f"eval/{m}/{t}/{sp}/n{r['n_demos']}/s{r['seed']}"

    def csv_rows(name: str) -> list[dict]:
        f = report_dir / name
        return list(csv.DictReader(open(f))) if f.exists() else []

    episodes: dict[str, list[dict]] = {}
    for r in csv_rows("episodes.csv"):
        episodes.setdefault(eval_uid(r), []).append(r)
    own_episodes: dict[str, list[dict]] = {}
    for r in csv_rows("own_starts_episodes.csv"):
        own_episodes.setdefault(f"own/{r['policy']}/{r['task']}/{r['spread']}/n{r['n_demos']}/s{r['seed']}",
                                []).append(r)
    runs = {f"train/{r['method']}/{r['task']}/{r['spread']}/n{r['n_demos']}/s{r['seed']}": r
            for r in csv_rows("runs.csv") if r["method"] != "simple"}
    own = {f"own/{r['policy']}/{r['task']}/{r['spread']}/n{r['n_demos']}/s{r['seed']}": r
           for r in csv_rows("own_starts.csv")}
    costs: dict[str, list[dict]] = {}
    for r in csv_rows("demos_cost.csv"):
        costs.setdefault(f"demos/{r['task']}/{r['spread']}", []).append(
            {k: r[k] for k in ("demonstrations", "attempts", "person_time_s", "hands_on_s")})

    def number(x: str) -> float | None:
        return float(x) if x != "" else None

    made, kept, missing = 0, 0, []
    for uid in wanted:
        u, d = by_id[uid], work / uid
        if (d / "done.json").exists():
            kept += 1
            continue
        rec: dict = {}
        rows: list[dict] = []
        if u.kind == "own_starts":
            if uid not in own:
                missing.append(uid)
                continue
            # Reports from before own_starts_episodes.csv hold the counts only.
            rec = {"successes": int(own[uid]["successes"]), "episodes": int(own[uid]["episodes"])}
            rows = own_episodes.get(uid, [])
        elif u.kind in ("eval_simple", "eval_learned"):
            rows = episodes.get(uid, [])
            if not rows:
                missing.append(uid)
                continue
            if u.kind == "eval_simple":
                rec["person_time_s"] = float(rows[0]["person_time_s"])
        if rows:
            d.mkdir(parents=True, exist_ok=True)
            with open(d / "episodes.csv", "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=EPISODE_FIELDS)
                w.writeheader()
                w.writerows({k: r[k] for k in EPISODE_FIELDS} for r in rows)
            rec.update(tally(read_episodes(d / "episodes.csv")))
        if u.kind == "train":
            r = runs.get(uid)
            p = u.params
            rec = {"steps": int(r["training_steps"]) if r else training_steps(g, p["policy"], p["task"]),
                   "train_s": number(r["training_wall_s"]) if r else None,
                   "train_cpu_s": number(r["training_cpu_s"]) if r else None,
                   "parameters": (manifest.get("parameters") or {}).get(uid),
                   "normalization_mapping": (manifest.get("normalization_mapping") or NORMALISATION)[p["policy"]],
                   "episodes": training_episodes(p["seed"], p["n"], g["demos"]["kept"])}
        elif u.kind == "demos":
            if uid not in costs:
                missing.append(uid)
                continue
            (d / "study").mkdir(parents=True, exist_ok=True)
            with open(d / "study" / "cost.csv", "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(costs[uid][0]))
                w.writeheader()
                w.writerows(costs[uid])
            rec = {"kept": len(costs[uid])}
        d.mkdir(parents=True, exist_ok=True)
        rec.update({"unit": uid, "kind": u.kind, "params": u.params, IMPORTED: mark})
        write_done(d, rec)
        made += 1
    lines = [f"{made} units imported from {report_dir} ({mark['git_revision']}), {kept} already done in {work}"]
    if missing:
        lines.append(f"{len(missing)} done there but not rebuildable from its files (to run again): {missing}")
    if unknown:
        lines.append(f"{len(unknown)} not units of this grid, left out: {unknown[:5]}")
    return "\n".join(lines)


def fx(x: float | None, decimals: int) -> str:
    """A number with a fixed count of decimals (a column keeps one count: tidy for pandas,
    polars and R, as tests/results_tidy.rs holds every committed CSV to); None is empty."""
    return "" if x is None or x == "" else f"{float(x):.{decimals}f}"


def report(g: dict, work: Path, out: Path, grid_path: Path) -> str:
    out.mkdir(parents=True, exist_ok=True)
    done = {}
    for u in units(g):
        f = work / u.id / "done.json"
        if f.exists():
            done[u.id] = (u, json.loads(f.read_text()))
    episodes_rows = []
    for uid, (u, rec) in done.items():
        if not u.kind.startswith("eval"):
            continue
        p = u.params
        if u.id.startswith("pipeline/"):
            method, n, seed = f"simple_{p['which']}", "", p["trial"]
        elif u.kind == "eval_simple":
            method, n, seed = "simple", "", p["trial"]
        else:
            method, n, seed = p["policy"], p["n"], p["seed"]
        ptime = ""
        if u.kind == "eval_simple":
            ptime = rec["person_time_s"]
        else:
            cost = list(csv.DictReader(open(work / f"demos/{p['task']}/{p['spread']}" / "study" / "cost.csv")))
            ptime = float(cost[p["n"] - 1]["person_time_s"])
        for r in read_episodes(work / uid / "episodes.csv"):
            episodes_rows.append({"method": method, "task": p["task"], "spread": p["spread"], "n_demos": n,
                                  "seed": seed, **r, "person_time_s": fx(ptime, 3)})
    with open(out / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["method", "task", "spread", "n_demos", "seed", "episode", "episode_seed",
                                          "success", "lerobot_success", "failures", "error_m", "person_time_s"])
        w.writeheader()
        w.writerows(episodes_rows)
    # One row per evaluated policy (a training run, or a SIMPLe trial).
    run_rows = []
    for uid, (u, rec) in done.items():
        if not u.kind.startswith("eval") or u.id.startswith("pipeline/"):
            continue
        p = u.params
        k, n = rec["successes"], rec["episodes"]
        lo, hi = wilson(k, n)
        mine = [r for r in episodes_rows if r["method"] == (p.get("policy") or "simple") and r["task"] == p["task"]
                and r["spread"] == p["spread"] and r["seed"] == (p.get("seed") if u.kind == "eval_learned" else p["trial"])
                and (u.kind == "eval_simple" or r["n_demos"] == p["n"])]
        train = done.get("train/" + u.id.removeprefix("eval/"), (None, {}))[1]
        run_rows.append({"task": p["task"], "spread": p["spread"], "method": p.get("policy") or "simple",
                         "n_demos": p.get("n", ""), "seed": p.get("seed", p.get("trial")), "episodes": n,
                         "successes": k, "ci95_low": fx(lo, 4), "ci95_high": fx(hi, 4),
                         "person_time_s": mine[0]["person_time_s"] if mine else "",
                         "training_steps": train.get("steps", ""), "training_wall_s": fx(train.get("train_s"), 1),
                         "training_cpu_s": fx(train.get("train_cpu_s"), 1),
                         "parameters": train.get("parameters", "")})
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["task", "spread", "method", "n_demos", "seed", "episodes", "successes",
                                          "ci95_low", "ci95_high", "person_time_s", "training_steps",
                                          "training_wall_s", "training_cpu_s", "parameters"])
        w.writeheader()
        w.writerows(run_rows)
    cells: dict[tuple, list] = {}
    for r in episodes_rows:
        cells.setdefault((r["method"], r["task"], r["spread"], r["n_demos"]), []).append(r)
    cell_rows = []
    for (m, t, s, n), rs in cells.items():
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        seeds = sorted({r["seed"] for r in rs}, key=int)
        pts = sorted({float(r["person_time_s"]) for r in rs})
        # Each training seed's (or SIMPLe trial's) own count, in seed order: the pooled
        # interval is a binomial one and does not hold the spread between seeds.
        per_seed = ";".join(f"{sum(r['success'] for r in rs if r['seed'] == sd)}/"
                            f"{sum(1 for r in rs if r['seed'] == sd)}" for sd in seeds)
        # The range of the seeds' own rates: the spread between training seeds (or trials),
        # which the pooled binomial interval does not hold.
        seed_rates = [sum(r["success"] for r in rs if r["seed"] == sd) / sum(1 for r in rs if r["seed"] == sd)
                      for sd in seeds]
        cell_rows.append({"method": m, "task": t, "spread": s, "n_demos": n, "seeds": len(seeds),
                          "successes_per_seed": per_seed,
                          "episodes": len(rs), "successes": k, "success_rate": k / len(rs),
                          "ci95_low": lo, "ci95_high": hi, "ci_method": "wilson",
                          "seed_rate_min": min(seed_rates), "seed_rate_max": max(seed_rates),
                          "person_time_s_mean": sum(pts) / len(pts)})
    decimals = {"success_rate": 4, "ci95_low": 4, "ci95_high": 4, "seed_rate_min": 4, "seed_rate_max": 4,
                "person_time_s_mean": 3}
    with open(out / "cells.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cell_rows[0].keys()) if cell_rows else ["method"])
        w.writeheader()
        w.writerows({k: fx(v, decimals[k]) if k in decimals else v for k, v in c.items()} for c in cell_rows)
    pipe = [c for c in cell_rows if c["method"].startswith("simple_")]
    with open(out / "pipeline_check.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["policy", "task", "spread", "episodes", "successes", "success_rate",
                                          "ci95_low", "ci95_high", "required", "passes"])
        w.writeheader()
        for c in pipe:
            known = c["method"] == "simple_final"
            w.writerow({"policy": "SIMPLe, crate_sync trial 0's final policy" if known
                        else "control: the same trial's uncorrected demonstration",
                        "task": c["task"], "spread": c["spread"], "episodes": c["episodes"],
                        "successes": c["successes"], "success_rate": fx(c["success_rate"], 4),
                        "ci95_low": fx(c["ci95_low"], 4), "ci95_high": fx(c["ci95_high"], 4),
                        "required": ">= 0.95" if known else "< 0.95 (the check can fail)",
                        "passes": str((c["success_rate"] >= 0.95) if known else (c["success_rate"] < 0.95)).lower()})
    own_rows = []
    for uid, (u, rec) in done.items():
        if u.kind == "own_starts":
            p = u.params
            lo, hi = wilson(rec["successes"], rec["episodes"])
            own_rows.append({"policy": p["policy"], "task": p["task"], "spread": p["spread"], "n_demos": p["n"],
                             "seed": p["seed"], "episodes": rec["episodes"], "successes": rec["successes"],
                             "success_rate": fx(rec["successes"] / rec["episodes"], 4), "ci95_low": fx(lo, 4),
                             "ci95_high": fx(hi, 4)})
    with open(out / "own_starts.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["policy", "task", "spread", "n_demos", "seed", "episodes", "successes",
                                          "success_rate", "ci95_low", "ci95_high"])
        w.writeheader()
        w.writerows(own_rows)
    demo_rows = []
    for uid, (u, rec) in done.items():
        if u.kind == "demos":
            for r in csv.DictReader(open(work / uid / "study" / "cost.csv")):
                demo_rows.append({"task": u.params["task"], "spread": u.params["spread"], **r})
    with open(out / "demos_cost.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["task", "spread", "demonstrations", "attempts", "person_time_s", "hands_on_s"])
        w.writeheader()
        w.writerows(demo_rows)
    params = {uid: rec.get("parameters") for uid, (u, rec) in done.items() if u.kind == "train"}
    from importlib.metadata import PackageNotFoundError, version

    try:
        lerobot_version = version("lerobot")
    except PackageNotFoundError:
        lerobot_version = None
    revision = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip() or None
    manifest = {"grid": g, "grid_file": str(grid_path), "git_revision": revision, "lerobot": lerobot_version, "units_done": sorted(done), "units_total": len(units(g)),
                "parameters": params, "std_floor": STD_FLOOR, "policy_args": POLICY_ARGS,
                "normalization_mapping": NORMALISATION}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    write_figure(cell_rows, out / "success_vs_person_time.svg")
    # The own-starts episodes join the failure table only (they are not evaluation cells); they
    # are written beside it, so that `import` can rebuild these units from the committed report.
    own_episodes = [{"method": f"{u.params['policy']}, own starts", "task": u.params["task"],
                     "spread": u.params["spread"], "n_demos": u.params["n"], "seed": u.params["seed"], **r}
                    for uid, (u, _) in done.items() if u.kind == "own_starts"
                    and (work / uid / "episodes.csv").exists()
                    for r in read_episodes(work / uid / "episodes.csv")]
    with open(out / "own_starts_episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["policy", "task", "spread", "n_demos", "seed", *EPISODE_FIELDS])
        w.writeheader()
        w.writerows({**{k: v for k, v in r.items() if k != "method"}, "policy": r["method"].split(",")[0]}
                    for r in own_episodes)
    write_readme(g, cell_rows, own_rows, episodes_rows + own_episodes, done, out, len(units(g)))
    return f"{len(done)} of {len(units(g))} units done; {len(cell_rows)} cells"


def reaching(cells: list[dict], n_max: int, n_seeds: int) -> list[dict]:
    """Per task and spread: SIMPLe's success rate and mean person-time, and for each learned
    policy the fewest demonstrations (and their person-time) whose cell, with all `n_seeds`
    training seeds evaluated, reaches that rate, or None where no such N up to `n_max` does.
    A fewer N whose cell reaches it on only some of its seeds is `provisional_n` (with its
    seed count): one seed's draw of demonstrations moves a model more than N does here, so it
    does not name a crossover."""
    rows = []
    for task, spread in sorted({(c["task"], c["spread"]) for c in cells if c["method"] == "simple"}):
        simple = next(c for c in cells if c["method"] == "simple" and c["task"] == task and c["spread"] == spread)
        for m in sorted({c["method"] for c in cells if c["task"] == task and c["spread"] == spread} - {"simple"}):
            if m.startswith("simple_"):
                continue
            mine = sorted((c for c in cells if c["method"] == m and c["task"] == task and c["spread"] == spread),
                          key=lambda c: int(c["n_demos"]))
            reaches = [c for c in mine if c["success_rate"] >= simple["success_rate"]]
            hit = next((c for c in reaches if int(c["seeds"]) >= n_seeds), None)
            early = next((c for c in reaches if hit is None or int(c["n_demos"]) < int(hit["n_demos"])), None)
            rows.append({"task": task, "spread": spread, "simple_rate": simple["success_rate"],
                         "simple_person_time_s": simple["person_time_s_mean"], "method": m,
                         "n_tried": [int(c["n_demos"]) for c in mine], "n_max": n_max,
                         "reached_at_n": int(hit["n_demos"]) if hit else None,
                         "person_time_s": hit["person_time_s_mean"] if hit else None,
                         "rate": hit["success_rate"] if hit else None,
                         "provisional_n": int(early["n_demos"]) if early else None,
                         "provisional_seeds": int(early["seeds"]) if early else None,
                         "provisional_rate": early["success_rate"] if early else None,
                         "provisional_person_time_s": early["person_time_s_mean"] if early else None})
    return rows


def failure_table(episodes: list[dict]) -> list[str]:
    """Markdown rows: per method, task, spread and N, how many of the failed episodes the judge
    failed on each criterion (an episode can fail several), and their median error, m."""
    groups: dict[tuple, list[dict]] = {}
    for r in episodes:
        if not r["success"] and r["failures"]:
            groups.setdefault((r["method"], r["task"], r["spread"], str(r["n_demos"])), []).append(r)
    rows = []
    for key in sorted(groups, key=lambda k: (k[1], k[2], k[0], k[3].zfill(3))):
        rs = groups[key]
        names: dict[str, int] = {}
        for r in rs:
            for n in r["failures"].split("+"):
                names[n] = names.get(n, 0) + 1
        med = statistics.median(float(r["error_m"]) for r in rs)
        what = ", ".join(f"{n} {k}" for n, k in sorted(names.items(), key=lambda x: (-x[1], x[0])))
        rows.append(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {len(rs)} | {what} | {med:.3f} |")
    return rows


def write_readme(g: dict, cells: list[dict], own: list[dict], episodes: list[dict], done: dict, out: Path,
                 total: int) -> None:
    """README.md: what was run, with which rules, and the cells so far."""
    params: dict[str, set] = {}
    for _, (u, rec) in done.items():
        if u.kind == "train" and rec.get("parameters") is not None:
            params.setdefault(u.params["policy"], set()).add(rec["parameters"])
    lengths = ", ".join(f"{episode_length(g, t)} ({t})" for t in g["tasks"])
    budgets = budgets_text(g)
    lines = [
        "# The benchmark: SIMPLe beside ACT and Diffusion Policy (issue 31)",
        "",
        f"{len(done)} of {total} units done (`scripts/benchmark plan` lists them in order; "
        "`scripts/benchmark` runs what is missing and rewrites this folder).",
        "",
        "* **Same environments, starts, judge and episode length.** Every method runs through "
        f"`lerobot-eval` (`--env.type=simple_bimanual`) on episodes seeded {g['eval']['eval_seed']} + i, "
        f"i < {g['eval']['episodes']}, for {lengths} steps at 30 Hz; success is the "
        "task's judge at the episode's end, as in the studies (the environment's `--env.judge_log`). "
        "`lerobot-eval`'s own flag is whether the judge would have passed the episode at any step "
        f"(`episodes.csv` `lerobot_success`): it differs in {sum(e['lerobot_success'] != e['success'] for e in episodes)} "
        f"of {len(episodes)} episodes here, and is never used for a rate. Each environment is "
        "its study's executions (the environments' defaults: the study's GGP, controller and "
        "execution sections).",
        "* **SIMPLe**: the final policy of each of trials "
        f"{g['simple']['trials']} of the task's study (one demonstration per arm plus the "
        "person's corrections), as lerobot's policy type `simple`; its person-time is the trial's "
        "(`trials.csv` `person_time_s`: demonstrations, correction rounds and the checks watched).",
        f"* **ACT, Diffusion Policy** (lerobot, state only: `observation.state` 16 and "
        "`observation.environment_state` 7, the object's pose): trained on N of the person's "
        f"complete two-arm demonstrations (N in {g['learned']['n_demos']}, training seeds "
        f"{g['learned']['seeds']}, each redrawing which N), {budgets} at batch "
        f"{g['learned']['batch_size']} for every N (fixed before any evaluation), the last checkpoint "
        f"evaluated; normalisation statistics from the N training episodes only, the environment "
        f"state mapped (ACT: MEAN_STD throughout; Diffusion: MIN_MAX, as its samples are clipped to "
        f"[-1, 1]), every standard deviation and half-range floored at {STD_FLOOR}. Parameters: "
        f"{'; '.join(f'{pol} ' + ', '.join(f'{n:,}' for n in sorted(ns)) for pol, ns in sorted(params.items())) or 'none trained yet'}. Their person-time is the "
        "person's clock until the N-th kept demonstration (`demos_cost.csv`; failed attempts count).",
        *[f"  * {name}: `{' '.join(a.removeprefix('--policy.') for a in args if a.startswith('--policy.'))}`"
          for name, args in POLICY_ARGS.items()],
        "* **What each sees**: SIMPLe its time belief and the arms' poses (it has no object frame); the "
        "learned policies the arms' poses and the object's pose, and no clock (the person's demonstrations "
        "hold still at the approach and the squeeze, where a state-only policy has to tell from its chunk "
        "when to go on).",
        "* **Pipeline check** (`pipeline_check.csv`): a policy known to succeed must reach 95 % through "
        "the same path, and its control must not.",
        "",
        "The cells pool their training seeds (SIMPLe: its trials); *per seed* gives each one's count, "
        "in seed order: the pooled Wilson interval is binomial and does not hold the spread between "
        "training seeds, which is large for the learned policies here.",
        "",
        "| method | task | spread | N | seeds | per seed | successes | rate | Wilson 95 % | person time, s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in sorted(cells, key=lambda c: (c["task"], c["spread"], c["method"], str(c["n_demos"]).zfill(3))):
        lines.append(f"| {c['method']} | {c['task']} | {c['spread']} | {c['n_demos']} | {c['seeds']} | "
                     f"{c['successes_per_seed'].replace(';', ', ')} | {c['successes']}/{c['episodes']} | {c['success_rate']:.2f} | "
                     f"{c['ci95_low']:.2f}–{c['ci95_high']:.2f} | {c['person_time_s_mean']:.0f} |")
    n_max = max(g["learned"]["n_demos"])
    n_seeds = len(g["learned"]["seeds"])
    reach = reaching(cells, n_max, n_seeds)
    if reach:
        lines += ["", "What each needs to reach SIMPLe's success rate (the fewest N whose cell, with all "
                  f"{n_seeds} training seeds evaluated, has a rate at least SIMPLe's; a fewer N that reaches it "
                  "on only some of its seeds so far is named beside it as provisional, not as the answer; "
                  "only the N evaluated so far):", "",
                  "| task | spread | SIMPLe: rate, person time | method | N tried | reached at N | person time, s |",
                  "|---|---|---|---|---|---|---|"]
        # A cell whose N_max model fails the second check on some seed gives no answer; what it
        # measured is still said beside that, with the failing seeds, so the reader sees both.
        bad_own: dict[tuple, list[str]] = {}
        for o in own:
            if float(o["success_rate"]) < 0.5:
                bad_own.setdefault((o["policy"], o["task"], o["spread"]), []).append(
                    f"seed {o['seed']} {o['successes']}/{o['episodes']}")
        for r in reach:
            if r["reached_at_n"] is None:
                where = (f"not reached at N = {n_max}" if n_max in r["n_tried"]
                         else f"not reached at N = {max(r['n_tried'])} (N = {n_max} not run yet)")
                pt = ""
            else:
                where, pt = f"{r['reached_at_n']} (rate {r['rate']:.2f})", f"{r['person_time_s']:.0f}"
            failing = bad_own.get((r["method"], r["task"], r["spread"]))
            if failing:
                measured = where + (f", {pt} s" if pt else "")
                where, pt = (f"no answer yet: its second pipeline check fails ({', '.join(failing)} of its own "
                             f"starts, below); measured: {measured}"), ""
            if r["provisional_n"] is not None and not failing:
                where += (f"; provisionally {r['provisional_n']} (rate {r['provisional_rate']:.2f} on "
                          f"{r['provisional_seeds']} of {n_seeds} seeds, "
                          f"{r['provisional_person_time_s']:.0f} s)")
            lines.append(f"| {r['task']} | {r['spread']} | {r['simple_rate']:.2f}, {r['simple_person_time_s']:.0f} s | "
                         f"{r['method']} | {', '.join(map(str, r['n_tried']))} | {where} | {pt} |")
    if own:
        failing = [r for r in own if float(r["success_rate"]) < 0.5]
        if failing:
            which = sorted({f"{r['policy']} on {r['task']} ({r['spread']})" for r in failing})
            lines += ["", f"**The second pipeline check fails** for {', '.join(which)}: {len(failing)} of {len(own)} "
                      f"models of N = {n_max} succeed on fewer than half of the starts of their own training "
                      "demonstrations. A learned policy that cannot redo what it was shown fails for a pipeline "
                      "or training reason, so those cells are not yet a comparison with SIMPLe."]
        lines += ["", f"The models of N = {n_max} on the starts of their own training demonstrations "
                  "(`own_starts.csv`; the second pipeline check):", "",
                  "| policy | task | spread | seed | successes | Wilson 95 % |", "|---|---|---|---|---|---|"]
        for r in own:
            lines.append(f"| {r['policy']} | {r['task']} | {r['spread']} | {r['seed']} | {r['successes']}/{r['episodes']} | "
                         f"{float(r['ci95_low']):.2f}–{float(r['ci95_high']):.2f} |")
    why = failure_table(episodes)
    if why:
        lines += ["", "Why episodes fail (`episodes.csv` `failures`, the judge's criteria at the episode's end):", "",
                  "| method | task | spread | N | failed episodes | criteria failed | median error, m |",
                  "|---|---|---|---|---|---|---|", *why]
    lines += ["", "Files: `runs.csv` (one row per evaluated policy: a training run or a SIMPLe trial, with its "
              "training steps, wall and CPU time; CPU time is empty for units run before it was recorded), `episodes.csv` (one row per evaluated episode), `cells.csv` (per method, task, spread and N: "
              "the pooled count and its Wilson interval, each seed's count, `seed_rate_min`/`max` the range of "
              "the seeds' own rates), `pipeline_check.csv`, "
              "`own_starts.csv` (and its episodes, `own_starts_episodes.csv`), `demos_cost.csv`, "
              "`success_vs_person_time.svg`, `manifest.json` (the grid and every rule). "
              "`python -m simple_bimanual.benchmark import --work DIR` rebuilds a work folder's records from "
              "this folder (without the models), so that a new machine goes on with the grid."]
    (out / "README.md").write_text("\n".join(lines) + "\n")


def write_figure(cells: list[dict], path: Path) -> None:
    """Success (Wilson 95 %) against the person's time, one panel per task and spread: each
    cell's pooled rate and interval, and each of its seeds' rates as open marks beside it."""
    panels = sorted({(c["task"], c["spread"]) for c in cells if not c["method"].startswith("simple_")})
    colours = {"simple": "#c0392b", "act": "#1f5fb4", "diffusion": "#1e8c46"}
    w, h = 520, 340
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * max(1, len(panels))}" height="{h}" '
             'font-family="DejaVu Sans, sans-serif" font-size="12">', '<rect width="100%" height="100%" fill="white"/>']
    for i, (task, spread) in enumerate(panels):
        x0 = i * w
        cs = [c for c in cells if c["task"] == task and c["spread"] == spread and not c["method"].startswith("simple_")]
        # The person's time on a log axis, from the decade below the shortest.
        ts = [c["person_time_s_mean"] for c in cs if c["person_time_s_mean"] > 0] or [10.0]
        lo10, hi10 = math.floor(math.log10(min(ts))), math.ceil(math.log10(max(ts) * 1.05))
        hi10 = max(hi10, lo10 + 1)
        px = lambda t: x0 + 60 + (w - 90) * (math.log10(max(t, 10**lo10)) - lo10) / (hi10 - lo10)
        py = lambda r: h - 50 - (h - 90) * r
        parts.append(f'<text x="{x0 + w / 2}" y="20" text-anchor="middle">{task}, {spread} spread</text>')
        parts.append(f'<line x1="{x0 + 60}" y1="{py(0)}" x2="{x0 + w - 30}" y2="{py(0)}" stroke="black"/>')
        parts.append(f'<line x1="{x0 + 60}" y1="{py(0)}" x2="{x0 + 60}" y2="{py(1)}" stroke="black"/>')
        for r in (0, 0.5, 1):
            parts.append(f'<text x="{x0 + 55}" y="{py(r) + 4}" text-anchor="end">{r:.1f}</text>')
        for e in range(lo10, hi10 + 1):
            parts.append(f'<text x="{px(10**e)}" y="{py(0) + 16}" text-anchor="middle">{10**e:g}</text>')
        parts.append(f'<text x="{x0 + w / 2}" y="{h - 12}" text-anchor="middle">the person\'s time, s (log)</text>')
        parts.append(f'<text x="{x0 + 15}" y="{h / 2}" transform="rotate(-90 {x0 + 15} {h / 2})" '
                     'text-anchor="middle">success (Wilson 95 %)</text>')
        for m, col in colours.items():
            pts = sorted((c for c in cs if c["method"] == m), key=lambda c: c["person_time_s_mean"])
            for c in pts:
                x = px(c["person_time_s_mean"])
                parts.append(f'<line x1="{x}" y1="{py(c["ci95_low"])}" x2="{x}" y2="{py(c["ci95_high"])}" stroke="{col}"/>')
                parts.append(f'<circle cx="{x}" cy="{py(c["success_rate"])}" r="3.5" fill="{col}"/>')
                # Each training seed (SIMPLe: trial) as an open mark beside the pooled cell.
                for part in c["successes_per_seed"].split(";"):
                    k, n = (int(v) for v in part.split("/"))
                    parts.append(f'<circle cx="{x + 7}" cy="{py(k / n)}" r="2.5" fill="none" stroke="{col}"/>')
            if len(pts) > 1:
                band = [f'{px(c["person_time_s_mean"])},{py(c["ci95_high"])}' for c in pts]
                band += [f'{px(c["person_time_s_mean"])},{py(c["ci95_low"])}' for c in reversed(pts)]
                parts.append(f'<polygon points="{" ".join(band)}" fill="{col}" fill-opacity="0.15" stroke="none"/>')
                d = " ".join(f'{px(c["person_time_s_mean"])},{py(c["success_rate"])}' for c in pts)
                parts.append(f'<polyline points="{d}" fill="none" stroke="{col}"/>')
        for j, (m, col) in enumerate(colours.items()):
            parts.append(f'<text x="{x0 + w - 120}" y="{45 + 15 * j}" fill="{col}">{m}</text>')
    parts.append("</svg>")
    path.write_text("\n".join(parts) + "\n")


DEFAULT_GRID = Path("experiments/benchmark/default.toml")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m simple_bimanual.benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["plan", "run", "report", "rescore", "import"])
    ap.add_argument("--from", dest="source", type=Path, default=None,
                    help="import: the report to rebuild the work folder's records from [the --out default]")
    ap.add_argument("--grid", type=Path, default=DEFAULT_GRID)
    ap.add_argument("--work", type=Path, default=Path("results/benchmark-work"))
    ap.add_argument("--out", type=Path, default=None,
                    help="where the report goes: results/benchmark for the default grid, WORK/report "
                         "for any other (a diagnostic grid never overwrites the committed report)")
    ap.add_argument("--shard", default="1/1", help="run every N-th unit from the K-th: K/N")
    ap.add_argument("--stage", type=int, default=6, help="run the units of stages 1 … STAGE only")
    ap.add_argument("--only", default=None, metavar="GLOBS",
                    help="run only the units (of the stages asked for) whose id matches one of these "
                         "comma-separated shell patterns, e.g. 'demos/*/wide,*/act/CrateSync-v0/wide/n50/s0'; "
                         "a unit whose inputs are not done waits")
    ap.add_argument("--jobs", type=int, default=2, help="worker threads of the `simple` runs")
    ap.add_argument("--simple", type=Path, default=Path(os.environ.get("SIMPLE_BIN", "target/release/simple")))
    a = ap.parse_args(argv)
    try:
        k, n = (int(x) for x in a.shard.split("/"))
        if not 1 <= k <= n:
            raise ValueError
    except ValueError:
        print(f"--shard is K/N with 1 <= K <= N, not {a.shard!r}", file=sys.stderr)
        return 2
    if not a.grid.exists():
        print(f"--grid: {a.grid} does not exist", file=sys.stderr)
        return 2
    g = load_grid(a.grid)
    if a.out is None:
        a.out = Path("results/benchmark") if a.grid.resolve() == DEFAULT_GRID.resolve() else a.work / "report"
    us = units(g)
    if a.command == "plan":
        for i, u in enumerate(us):
            print(f"{i:4d} stage {u.stage} {u.id}")
        return 0
    if a.command == "report":
        print(report(g, a.work, a.out, a.grid))
        return 0
    if a.command == "rescore":
        print(rescore(g, a.work))
        return 0
    if a.command == "import":
        src = a.source or a.out
        if not (src / "manifest.json").exists():
            print(f"--from: {src} holds no report (no manifest.json)", file=sys.stderr)
            return 2
        a.work.mkdir(parents=True, exist_ok=True)
        print(import_report(g, src, a.work))
        return 0
    runner = Runner(g, a.work, a.simple.resolve(), a.jobs)
    mine = [u for i, u in enumerate(us) if i % n == k - 1 and u.stage <= a.stage]
    if a.only is not None:
        globs = [x.strip() for x in a.only.split(",") if x.strip()]
        if not globs:
            print("--only names no pattern", file=sys.stderr)
            return 2
        mine = [u for u in mine if any(fnmatch.fnmatchcase(u.id, x) for x in globs)]
        if not mine:
            print(f"--only {a.only!r} matches no unit up to stage {a.stage} (`plan` lists them)", file=sys.stderr)
            return 2
    todo = [u for u in mine if not runner.done(u.id)]
    by_id = {u.id: u for u in us}
    print(f"benchmark: {len(mine)} units in shard {k}/{n} up to stage {a.stage}, {len(todo)} to run", flush=True)
    waiting, failed = [], []
    for i, u in enumerate(todo):
        if runner.done(u.id):
            continue
        if not all(runner.done(d) for d in u.needs):
            waiting.append(u.id)
            continue
        if not runner.claim(u.id):
            print(f"[{i + 1}/{len(todo)}] {u.id}: another runner has it", flush=True)
            continue
        t0 = time.time()
        print(f"[{i + 1}/{len(todo)}] {u.id} ...", flush=True)
        try:
            for dep in u.needs:
                if runner.imported(dep):
                    if not runner.claim(dep):
                        raise Busy(dep)
                    try:
                        runner.redo_imported(by_id[dep])
                    finally:
                        runner.release(dep)
            rec = runner.run(u)
        except Busy as e:
            waiting.append(u.id)
            print(f"[{i + 1}/{len(todo)}] {u.id}: another runner is running {e} again", flush=True)
            continue
        except (RuntimeError, OSError, KeyError, ValueError, json.JSONDecodeError) as e:
            # Recorded and left without its done.json: the next pass retries it; the rest of
            # the grid goes on.
            (runner.dir(u.id) / "failed.txt").write_text(f"{type(e).__name__}: {e}\n")
            failed.append(u.id)
            print(f"[{i + 1}/{len(todo)}] {u.id} FAILED: {e}", flush=True)
            continue
        finally:
            runner.release(u.id)
        (runner.dir(u.id) / "failed.txt").unlink(missing_ok=True)
        brief = {k2: rec[k2] for k2 in ("successes", "episodes", "kept", "parameters") if k2 in rec}
        print(f"[{i + 1}/{len(todo)}] {u.id} done in {time.time() - t0:.0f} s {brief}", flush=True)
    if waiting:
        print(f"benchmark: {len(waiting)} units wait for others' outputs (run again): {waiting[:5]} ...", flush=True)
    if failed:
        print(f"benchmark: {len(failed)} units failed (each folder's failed.txt says why; run again to "
              f"retry them): {failed}", file=sys.stderr, flush=True)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
