"""The benchmark's scoring, without lerobot: success is the judge's verdict at an episode's end
(the environment's log), lerobot-eval's any-step flag is kept beside it, a lost flag or a
missing verdict is a pipeline fault, and `rescore` brings an old work folder up to date."""

import csv
import json

import pytest

from simple_bimanual import benchmark

GRID = {
    "tasks": ["CrateSync-v0"],
    "spreads": {"default": []},
    "demos": {"kept": 1, "max_attempts": 1, "seed": 0},
    "learned": {"policies": ["act"], "n_demos": [1], "seeds": [0], "steps": 2, "batch_size": 2},
    "simple": {"trials": [0]},
    "eval": {"episodes": 3, "eval_seed": 100, "episode_length": 9},
}


def unit(root, uid, flags, verdicts, old_episodes=True):
    """A finished evaluation unit as an older runner left it: lerobot-eval's flags, the
    judge's log (None: no log) and episodes.csv without lerobot_success."""
    d = root / uid
    (d / "eval").mkdir(parents=True)
    (d / "eval" / "eval_info.json").write_text(json.dumps({"per_task": [{"metrics": {"successes": flags}}]}))
    if verdicts is not None:
        (d / "judge.jsonl").write_text("".join(json.dumps(v) + "\n" for v in verdicts))
    if old_episodes:
        with open(d / "episodes.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["episode", "episode_seed", "success"])
            w.writeheader()
            w.writerows({"episode": i, "episode_seed": 100 + i, "success": s} for i, s in enumerate(flags))
    (d / "done.json").write_text(json.dumps({"successes": sum(flags), "episodes": len(flags)}))
    return d


def verdict(seed, success, failures="", error_m=0.01):
    return {"episode_seed": seed, "success": success, "failures": failures, "error_m": error_m}


def test_success_is_the_verdict_at_the_end_and_a_lost_flag_raises(tmp_path):
    # Episode 101 passed the judge on the way (lerobot's flag) but ended off the target.
    d = unit(tmp_path, "u", [True, True, False],
             [verdict(100, True), verdict(101, False, "off_target", 0.059), verdict(102, False, "not_lifted", 0.39)])
    rows = benchmark.episode_rows(d, 100, 3)
    assert [r["success"] for r in rows] == [True, False, False]
    assert [r["lerobot_success"] for r in rows] == [True, True, False]
    assert rows[1]["failures"] == "off_target" and rows[1]["error_m"] == "0.0590"
    written = list(csv.DictReader(open(d / "episodes.csv")))
    assert [r["success"] for r in written] == ["True", "False", "False"]
    # Only the seeds asked for are kept.
    assert [r["episode_seed"] for r in benchmark.episode_rows(d, 100, 3, keep={102})] == [102]
    # A success at the end that lerobot-eval never saw: the flag was lost on the way.
    lost = unit(tmp_path, "lost", [False, False, False], [verdict(100, True), verdict(101, False), verdict(102, False)])
    with pytest.raises(RuntimeError, match="lerobot-eval saw no success"):
        benchmark.episode_rows(lost, 100, 3)
    missing = unit(tmp_path, "missing", [False, False, False], [verdict(100, False)])
    with pytest.raises(RuntimeError, match="no verdict"):
        benchmark.episode_rows(missing, 100, 3)
    with pytest.raises(RuntimeError, match="gave 3 episodes, not 4"):
        benchmark.episode_rows(d, 100, 4)


def test_rescore_rescores_from_the_log_and_reruns_what_has_none(tmp_path):
    g = GRID
    with_log = unit(tmp_path, "pipeline/final", [True, True, True],
                    [verdict(100, True), verdict(101, False, "off_target"), verdict(102, True)])
    without = unit(tmp_path, "pipeline/uncorrected", [False, False, False], None)
    said = benchmark.rescore(g, tmp_path)
    assert "pipeline/final: 2/3 at the end (3 by lerobot-eval)" in said, said
    assert "pipeline/uncorrected: no judge's log, to run again" in said, said
    rec = json.loads((with_log / "done.json").read_text())
    assert (rec["successes"], rec["episodes"], rec["lerobot_successes"]) == (2, 3, 3)
    assert not (without / "done.json").exists() and (without / "done.before-rescore.json").exists()
    # A second pass finds nothing left to do.
    assert benchmark.rescore(g, tmp_path) == "nothing to rescore"


def test_episode_and_budget_per_task_and_policy_and_each_episode_outlasts_its_study(root):
    """The grid's episode length is per task (one number for all, or a table that must name
    every task), and the committed grid gives each task more time than every committed
    execution of its study took (a policy cut off before the end would fail for the grid's
    reason, not its own)."""
    table = dict(GRID, eval={**GRID["eval"], "episode_length": {"CrateSync-v0": 900, "Handover-v0": 1800}})
    assert benchmark.episode_length(table, "Handover-v0") == 1800
    assert benchmark.episode_length(GRID, "Handover-v0") == 9
    with pytest.raises(SystemExit, match="CrateAsync-v0"):
        benchmark.episode_length(table, "CrateAsync-v0")
    # The training budget likewise, per policy, and within a policy per task.
    budgets = dict(GRID, learned={**GRID["learned"], "steps": {
        "act": {"CrateSync-v0": 2000, "Handover-v0": 10000}, "diffusion": 10000}})
    assert benchmark.training_steps(budgets, "diffusion", "Handover-v0") == 10000
    assert benchmark.training_steps(budgets, "act", "CrateSync-v0") == 2000
    assert benchmark.training_steps(budgets, "act", "Handover-v0") == 10000
    assert benchmark.training_steps(GRID, "diffusion", "CrateSync-v0") == 2
    with pytest.raises(SystemExit, match="vqbet"):
        benchmark.training_steps(budgets, "vqbet", "CrateSync-v0")
    with pytest.raises(SystemExit, match="CrateAsync-v0"):
        benchmark.training_steps(budgets, "act", "CrateAsync-v0")
    g = benchmark.load_grid(root / "experiments" / "benchmark" / "default.toml")
    for task, study in benchmark.STUDY_OF_TASK.items():
        rows = list(csv.DictReader(open(root / "results" / study / "executions.csv")))
        longest = max(float(r["duration_s"]) for r in rows)
        assert benchmark.episode_length(g, task) / 30.0 > longest, (task, longest)


def test_a_clipping_policys_normalised_training_actions_lie_inside_its_clip(tmp_path):
    """Diffusion Policy clips each denoised action to [-1, 1] in normalised units: the actions it
    trains on must all lie inside, or it can never command them (under MEAN_STD, a plate's
    reach to the crate and its lift lie beyond one standard deviation). Statistics come from
    the training episodes only; a frame of another episode may lie outside."""
    np = pytest.importorskip("numpy")
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    root = tmp_path / "dataset"
    (root / "data" / "chunk-000").mkdir(parents=True)
    (root / "meta").mkdir()
    rows = []
    for ep in range(3):
        # A reach held still, then a lift: the mass of the frames sits at the ends, as the
        # person's demonstrations do; episode 2 lifts 10 cm higher than the others.
        z = np.concatenate([np.full(60, 0.39), np.linspace(0.39, 0.69 + 0.1 * (ep == 2), 10), np.full(30, 0.69)])
        for k, zk in enumerate(z):
            a = [0.54, -0.17, zk, 1.0, 0.0, 0.0, 0.0, 0.0] * 2
            rows.append({"episode_index": ep, "frame_index": k, "action": a,
                         "observation.state": a, "observation.environment_state": [0.54, 0.0, zk - 0.01, 1, 0, 0, 0]})
    t = pa.Table.from_pylist(rows)
    pq.write_table(t, root / "data" / "chunk-000" / "file-000.parquet")
    (root / "meta" / "stats.json").write_text(json.dumps({}))
    benchmark.write_subset_stats(root, [0, 1])
    assert benchmark.clipped_fraction(root, [0, 1], "diffusion") == 0.0
    # The statistics are those of episodes 0 and 1 only: episode 2's higher lift lies beyond
    # their range (it would clip, had the model been trained on it with these statistics).
    assert benchmark.clipped_fraction(root, [0, 1, 2], "diffusion") > 0.0
    # The control: the same actions under MEAN_STD lie partly outside [-1, 1].
    saved = benchmark.NORMALISATION["diffusion"]
    try:
        benchmark.NORMALISATION["diffusion"] = dict(saved, ACTION="MEAN_STD")
        assert benchmark.clipped_fraction(root, [0, 1], "diffusion") > 0.01
    finally:
        benchmark.NORMALISATION["diffusion"] = saved
    # ACT does not clip its regression.
    assert benchmark.clipped_fraction(root, [0, 1], "act") == 0.0


def test_a_model_trained_another_way_stops_the_runner_instead_of_being_reused(tmp_path):
    """A finished training unit counts only if it was trained as the benchmark trains now: its
    budget and its normalisation (a record without one is from before the record named it,
    when every policy ran MEAN_STD: right for ACT, the clipping defect for Diffusion)."""
    runner = benchmark.Runner(GRID, tmp_path, tmp_path / "simple", 1)

    def trained(policy, **rec):
        uid = f"train/{policy}/CrateSync-v0/default/n1/s0"
        (tmp_path / uid).mkdir(parents=True, exist_ok=True)
        (tmp_path / uid / "done.json").write_text(json.dumps({"steps": 2, **rec}))
        return uid

    assert runner.done(trained("act"))
    assert runner.done(trained("diffusion", normalization_mapping=benchmark.NORMALISATION["diffusion"]))
    with pytest.raises(SystemExit, match="normalisation"):
        runner.done(trained("diffusion"))
    with pytest.raises(SystemExit, match="trained for 3 steps"):
        runner.done(trained("act", steps=3))
    assert not runner.done("train/act/CrateSync-v0/default/n5/s0")


def test_a_diagnostic_grid_reports_into_its_work_folder_not_the_committed_report(tmp_path, monkeypatch):
    """The committed report (results/benchmark) is the default grid's; a runner of another grid
    (a diagnostic) writes its report into its own work folder unless told otherwise."""
    import tomllib

    monkeypatch.chdir(tmp_path)
    other = tmp_path / "diagnostic.toml"
    other.write_text("\n".join(f"{k} = {json.dumps(v)}" for k, v in GRID.items() if not isinstance(v, dict)) + "\n"
                     + "".join(f"[{k}]\n" + "".join(f"{kk} = {json.dumps(vv)}\n" for kk, vv in v.items())
                               for k, v in GRID.items() if isinstance(v, dict)))
    assert tomllib.loads(other.read_text()) == GRID
    work = tmp_path / "work"
    work.mkdir()
    assert benchmark.main(["report", "--grid", str(other), "--work", str(work)]) == 0
    assert (work / "report" / "cells.csv").exists()
    assert not (tmp_path / "results" / "benchmark").exists()


def test_a_crossover_is_named_only_on_all_seeds_and_one_seeds_draw_is_provisional():
    """SIMPLe at 0.33: ACT's N = 5 reaches it on one of three seeds, N = 25 on all three. The
    answer is N = 25 with N = 5 provisional beside it; with N = 5's three seeds below SIMPLe's
    rate, nothing provisional; with no cell reaching it, no answer (and no provisional one)."""
    def cell(method, n, seeds, rate, t):
        return {"method": method, "task": "CrateSync-v0", "spread": "wide", "n_demos": n, "seeds": seeds,
                "success_rate": rate, "person_time_s_mean": t}
    simple = cell("simple", "", 3, 1 / 3, 203.0)
    r, = benchmark.reaching([simple, cell("act", 1, 3, 0.0, 73.0), cell("act", 5, 1, 1.0, 367.0),
                             cell("act", 25, 3, 0.7, 1753.0)], n_max=50, n_seeds=3)
    assert (r["reached_at_n"], r["person_time_s"]) == (25, 1753.0)
    assert (r["provisional_n"], r["provisional_seeds"], r["provisional_person_time_s"]) == (5, 1, 367.0)
    r, = benchmark.reaching([simple, cell("act", 5, 3, 0.3, 367.0), cell("act", 25, 3, 0.7, 1753.0)],
                            n_max=50, n_seeds=3)
    assert (r["reached_at_n"], r["provisional_n"]) == (25, None)
    r, = benchmark.reaching([simple, cell("act", 5, 1, 0.2, 367.0), cell("act", 50, 3, 0.3, 4121.0)],
                            n_max=50, n_seeds=3)
    assert (r["reached_at_n"], r["provisional_n"]) == (None, None)


def finished(root, uid, rec, episodes=None):
    """A unit as the runner leaves it: its done.json and, for an evaluation, episodes.csv."""
    d = root / uid
    d.mkdir(parents=True, exist_ok=True)
    if episodes is not None:
        with open(d / "episodes.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=benchmark.EPISODE_FIELDS)
            w.writeheader()
            w.writerows({"episode": i, "episode_seed": 100 + i, "success": s, "lerobot_success": s or i == 2,
                         "failures": "" if s else "off_target", "error_m": f"{0.01 + 0.02 * i:.4f}"}
                        for i, s in enumerate(episodes))
        rec = {**benchmark.tally(benchmark.read_episodes(d / "episodes.csv")), **rec}
    (d / "done.json").write_text(json.dumps(rec))
    return d


def whole_grid(root):
    """Every unit of GRID done, as a runner would have left them (the models and datasets aside)."""
    t, s = "CrateSync-v0", "default"
    finished(root, f"simple/{t}/{s}", {"wall_s": 9.0})
    finished(root, "pipeline/final", {"person_time_s": 83.028}, [True, True, True])
    finished(root, "pipeline/uncorrected", {"person_time_s": 83.028}, [False, False, False])
    finished(root, f"eval/simple/{t}/{s}/t0", {"person_time_s": 83.028}, [True, False, True])
    demos = finished(root, f"demos/{t}/{s}", {"kept": 1})
    (demos / "study").mkdir()
    (demos / "study" / "cost.csv").write_text("demonstrations,attempts,person_time_s,hands_on_s\n1,2,45.251,22.513\n")
    key = f"act/{t}/{s}/n1/s0"
    finished(root, f"train/{key}", {"episodes": [0], "steps": 2, "train_s": 12.5, "train_cpu_s": 20.1,
                                    "parameters": 1234, "normalization_mapping": benchmark.NORMALISATION["act"]})
    finished(root, f"eval/{key}", {}, [False, True, False])
    finished(root, f"own/{key}", {}, [True, False, True])


def test_a_report_imported_into_a_new_work_folder_reports_the_same(tmp_path, monkeypatch):
    """A new machine has the committed report, not the work folder: `import` rebuilds the units'
    records from the report, and the report of the rebuilt folder is the same bytes (its manifest's
    revision aside). An imported set of demonstrations is run again before a training needs its
    files, and must give the same cost; an imported training stops the evaluation that needs its
    model."""
    monkeypatch.chdir(tmp_path)
    first, second = tmp_path / "first", tmp_path / "second"
    whole_grid(first)
    benchmark.report(GRID, first, tmp_path / "report", tmp_path / "grid.toml")
    said = benchmark.import_report(GRID, tmp_path / "report", second)
    assert said.startswith(f"{len(benchmark.units(GRID))} units imported"), said
    benchmark.report(GRID, second, tmp_path / "again", tmp_path / "grid.toml")
    for f in sorted((tmp_path / "report").iterdir()):
        if f.name != "manifest.json":
            assert f.read_bytes() == (tmp_path / "again" / f.name).read_bytes(), f.name
    # A second import leaves what is done alone.
    assert benchmark.import_report(GRID, tmp_path / "report", second).startswith(
        f"0 units imported from {tmp_path / 'report'}")

    runner = benchmark.Runner(GRID, second, tmp_path / "simple", 1)
    by_id = {u.id: u for u in benchmark.units(GRID)}
    demos = by_id["demos/CrateSync-v0/default"]
    assert runner.imported(demos.id) and runner.done(demos.id)
    redone = {"cost": "demonstrations,attempts,person_time_s,hands_on_s\n1,2,45.251,22.513\n"}

    def demos_again(u):
        (runner.dir(u.id) / "study").mkdir(parents=True)
        (runner.dir(u.id) / "study" / "cost.csv").write_text(redone["cost"])
        return {"kept": 1}

    monkeypatch.setattr(runner, "demos", demos_again)
    monkeypatch.setattr(benchmark.subprocess, "run", lambda *a, **k: type("R", (), {"stdout": "", "returncode": 0})())
    runner.redo_imported(demos)
    assert not runner.imported(demos.id)
    # Demonstrations that come out otherwise than the imported ones: the imported record is put back.
    benchmark.write_done(runner.dir(demos.id), {**json.loads((runner.dir(demos.id) / "done.json").read_text()),
                                                benchmark.IMPORTED: {"from": "report"}})
    redone["cost"] = "demonstrations,attempts,person_time_s,hands_on_s\n1,3,61.0,22.513\n"
    with pytest.raises(RuntimeError, match="differ from the imported ones"):
        runner.redo_imported(demos)
    assert runner.imported(demos.id)
    with pytest.raises(RuntimeError, match="without its model"):
        runner.redo_imported(by_id["train/act/CrateSync-v0/default/n1/s0"])
