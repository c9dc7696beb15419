"""The lerobot plugin (python/lerobot_env_simple_bimanual), in lerobot itself: found by lerobot's
third-party plugin discovery, its vector environments made by lerobot's factory, its
observations mapped to the policy features lerobot expects, its success reported where
lerobot-eval reads it. Runs only where lerobot is installed (tests/python.rs runs it in the
cached lerobot venv)."""

import subprocess
import sys

import numpy as np
import pytest

lerobot = pytest.importorskip("lerobot")

from lerobot.envs.configs import EnvConfig  # noqa: E402
from lerobot.envs.factory import make_env, make_env_config  # noqa: E402
from lerobot.envs.utils import env_to_policy_features, preprocess_observation  # noqa: E402


@pytest.fixture(scope="module")
def plugin():
    from lerobot.utils.import_utils import register_third_party_plugins

    major, minor = (int(x) for x in lerobot.__version__.split(".")[:2])
    if (major, minor) < (0, 5):
        pytest.skip(f"lerobot {lerobot.__version__}: env plugins are discovered and made by gym_id from 0.5 on")
    register_third_party_plugins()
    return EnvConfig.get_choice_class("simple_bimanual")


def test_lerobot_discovers_the_plugin(plugin):
    assert plugin.__module__ == "lerobot_env_simple_bimanual"
    cfg = make_env_config("simple_bimanual", task="Handover-v0")
    assert cfg.gym_id == "SimpleBimanual/Handover-v0"
    features = env_to_policy_features(cfg)
    assert features["observation.state"].shape == (16,)
    assert features["observation.environment_state"].shape == (7,)
    assert features["action"].shape == (16,)


def test_lerobot_steps_the_env_and_reads_its_judge(plugin):
    cfg = make_env_config("simple_bimanual", task="CrateSync-v0", episode_length=4)
    envs = make_env(cfg, n_envs=1)
    vec = envs["simple_bimanual"][0]
    obs, _ = vec.reset(seed=[3])
    batch = preprocess_observation(obs)
    # What the policy is given is the environment's observation, as float32.
    assert np.array_equal(batch["observation.state"].numpy(), obs["agent_pos"].astype(np.float32))
    assert batch["observation.environment_state"].shape == (1, 7)
    assert vec.call("_max_episode_steps")[0] == 4
    assert "crate" in vec.call("task_description")[0]
    home = vec.call("home")[0]
    for k in range(4):
        obs, reward, terminated, truncated, info = vec.step(home[None, :].astype(np.float32))
    # Truncated at the episode's length; holding the home poses lifts nothing: the judge says
    # so where lerobot-eval looks (the info of the last step).
    assert truncated[0] and not terminated[0]
    assert not info["is_success"][0]
    assert reward[0] == 0.0
    vec.close()


def test_lerobot_renders_the_pixels_it_declares(plugin):
    cfg = make_env_config(
        "simple_bimanual", task="CrateAsync-v0", obs_type="pixels_agent_pos",
        observation_width=64, observation_height=48, episode_length=2,
    )
    features = env_to_policy_features(cfg)
    assert features["observation.images.front"].shape == (3, 48, 64)
    vec = make_env(cfg, n_envs=1)["simple_bimanual"][0]
    obs, _ = vec.reset(seed=[0])
    batch = preprocess_observation(obs)
    img = batch["observation.images.front"]
    assert tuple(img.shape) == (1, 3, 48, 64)
    assert 0.0 <= float(img.min()) and float(img.max()) <= 1.0 and float(img.std()) > 0.02
    vec.close()


def test_the_benchmark_pipeline_on_a_tiny_grid(tmp_path, simple_bin, root):
    """The benchmark's whole path on a tiny grid (issue 31; the real grid is hours): SIMPLe's
    policy known to succeed (crate_sync's corrected policy) succeeds through lerobot-eval and
    its control (the uncorrected demonstration, which the study shows failing on the higher
    crate) fails through the same path, so the success flag survives lerobot's vector env and
    can be false; the person's demonstrations train an ACT and a Diffusion Policy (2 steps
    each) whose evaluations (one episode per policy kind) and person-time reach the report."""
    major, minor = (int(x) for x in lerobot.__version__.split(".")[:2])
    if (major, minor) < (0, 6):
        pytest.skip(f"lerobot {lerobot.__version__}: the benchmark is built on lerobot 0.6 (policy plugins, env sets)")
    pytest.importorskip("lerobot_policy_simple_bimanual")
    from simple_bimanual import benchmark

    # 450 policy steps (15 s): longer than every execution of crate_sync (12.8 s), as the
    # committed grid's 900 are (SIMPLe's succeeds from step ~303 on), and half their cost in
    # each of the seven evaluations.
    grid = tmp_path / "grid.toml"
    grid.write_text(
        'tasks = ["CrateSync-v0"]\n[spreads]\ndefault = []\n'
        "[demos]\nkept = 1\nmax_attempts = 2\nseed = 0\n"
        '[learned]\npolicies = ["act", "diffusion"]\nn_demos = [1]\nseeds = [0]\nsteps = 2\nbatch_size = 2\n'
        "[simple]\ntrials = [0]\nquick = true\n"
        "[eval]\nepisodes = 1\neval_seed = 100000\nepisode_length = 450\n"
    )
    work, out = tmp_path / "work", tmp_path / "out"
    args = ["--grid", str(grid), "--work", str(work), "--out", str(out), "--simple", simple_bin]
    # --only runs the matching units alone (here the person's demonstrations), and refuses a
    # pattern that matches nothing (exit 2, nothing run).
    assert benchmark.main(["run", "--stage", "4", "--only", "nothing/*", *args]) == 2
    assert not work.exists() or not any(work.iterdir())
    assert benchmark.main(["run", "--stage", "4", "--only", "demos/*", *args]) == 0
    assert (work / "demos/CrateSync-v0/default/done.json").exists() and not (work / "train").exists()
    # Two runners side by side share the grid (a lock per unit; a unit whose inputs another
    # runner is still making waits for the next pass), then one more pass runs what waited.
    runners = [subprocess.Popen([sys.executable, "-m", "simple_bimanual.benchmark", "run", "--stage", "4", *args],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for _ in range(2)]
    logs = [r.communicate()[0] for r in runners]
    assert [r.returncode for r in runners] == [0, 0], logs
    ran = [{line.split()[1] for line in log.splitlines() if line.startswith("[") and " done in " in line}
           for log in logs]
    assert not ran[0] & ran[1], ("a unit ran twice", logs)
    assert benchmark.main(["run", "--stage", "4", *args]) == 0
    benchmark.main(["report", *args])
    import csv

    check = {r["policy"].split(",")[0]: r for r in csv.DictReader(open(out / "pipeline_check.csv"))}
    assert check["SIMPLe"]["successes"] == "1" and check["SIMPLe"]["passes"] == "true", check
    assert check["control: the same trial's uncorrected demonstration"]["passes"] == "true", check
    cells = {(r["method"], r["n_demos"]): r for r in csv.DictReader(open(out / "cells.csv"))}
    for kind in ("act", "diffusion"):
        c = cells[(kind, "1")]
        assert c["episodes"] == "1" and float(c["person_time_s_mean"]) > 10.0, c
    runs = list(csv.DictReader(open(out / "runs.csv")))
    assert {r["method"] for r in runs} == {"simple", "act", "diffusion"}
    assert all(int(r["parameters"]) > 0 and r["training_steps"] == "2" for r in runs if r["method"] != "simple")
    # The second pipeline check ran each kind on the start of its one training demonstration:
    # the kept attempt's episode seed, not the evaluation's.
    own = {r["policy"]: r for r in csv.DictReader(open(out / "own_starts.csv"))}
    assert set(own) == {"act", "diffusion"} and all(r["episodes"] == "1" for r in own.values()), own
    attempts = list(csv.DictReader(open(work / "demos/CrateSync-v0/default/study/attempts.csv")))
    kept_seed = next(a["episode_seed"] for a in attempts if a["kept_episode"] == "0")
    for kind in ("act", "diffusion"):
        ep = list(csv.DictReader(open(work / f"own/{kind}/CrateSync-v0/default/n1/s0/episodes.csv")))
        assert [e["episode_seed"] for e in ep] == [kept_seed], (ep, kept_seed)
    # Every episode carries the judge's verdict from the environment's own log (evaluate()
    # refuses a log that disagrees with lerobot-eval's flag): SIMPLe's corrected policy with
    # no failed criterion and the crate within the success radius, its control with some.
    eps = list(csv.DictReader(open(out / "episodes.csv")))
    final = [e for e in eps if e["method"] == "simple_final"]
    control = [e for e in eps if e["method"] == "simple_uncorrected"]
    assert final and all(e["failures"] == "" and float(e["error_m"]) < 0.05 for e in final), final
    assert control and all(e["failures"] != "" for e in control), control
    # A second pass finds every unit done and runs nothing.
    assert benchmark.main(["run", "--stage", "4", *args]) == 0
