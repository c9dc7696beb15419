"""The Gymnasium environments: Gymnasium's own checker, determinism per seed, bad actions
refused without touching the simulation, the images."""

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import simple_bimanual as sb


def near_home(env, rng, scale=0.02):
    """An action a few cm from the home poses (a plausible policy's output)."""
    a = env.unwrapped.home().copy()
    for k in (0, 8):
        a[k : k + 3] += rng.uniform(-scale, scale, 3)
    return a


@pytest.mark.parametrize("task", sb.TASKS)
def test_gymnasium_env_checker_passes(task):
    env = gym.make(f"SimpleBimanual/{task}", disable_env_checker=True)
    # check_env raises on any failure of the API (spaces, seeding, step and reset results).
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space["agent_pos"].shape == (16,)
    assert env.observation_space["environment_state"].shape == (7,)
    assert env.action_space.shape == (16,)


def test_env_checker_with_pixels_and_render():
    env = gym.make(
        "SimpleBimanual/CrateSync-v0",
        obs_type="pixels_agent_pos",
        render_mode="rgb_array",
        observation_width=96,
        observation_height=64,
        disable_env_checker=True,
    )
    check_env(env.unwrapped, skip_render_check=False)
    obs, _ = env.reset(seed=3)
    (cam,) = env.unwrapped.cameras
    img = obs["pixels"][cam]
    assert img.shape == (64, 96, 3) and img.dtype == np.uint8
    # A picture of the scene, not a blank buffer: the table, arms and crate differ in colour.
    assert img.reshape(-1, 3).std(axis=0).max() > 10
    # render() shows what the observation shows.
    assert np.array_equal(env.render(), img)


def run(env, seed, steps=20, action_seed=7):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs["agent_pos"].tobytes() + obs["environment_state"].tobytes()]
    for _ in range(steps):
        obs, *_ = env.step(near_home(env, rng))
        out.append(obs["agent_pos"].tobytes() + obs["environment_state"].tobytes())
    return out


@pytest.mark.parametrize("task", ["CrateSync-v0", "Handover-v0"])
def test_same_seed_same_bytes_other_seed_other_start(task):
    a = gym.make(f"SimpleBimanual/{task}")
    b = gym.make(f"SimpleBimanual/{task}")
    first, again, other = run(a, 11), run(b, 11), run(a, 12)
    assert first == again
    # The control: another seed puts the object elsewhere (uniform within ±1 cm), so the
    # comparison above could fail.
    assert first[0] != other[0]
    # The same environment reset to the first seed again repeats itself too.
    assert run(a, 11) == first


def test_bad_actions_raise_and_change_nothing():
    env = gym.make("SimpleBimanual/CrateSync-v0")
    ref = gym.make("SimpleBimanual/CrateSync-v0")
    rng = np.random.default_rng(0)
    good = [near_home(env, rng) for _ in range(3)]
    env.reset(seed=5)
    ref.reset(seed=5)
    env.step(good[0])
    ref.step(good[0])
    nan = good[1].copy()
    nan[2] = np.nan
    inf = good[1].copy()
    inf[9] = np.inf
    zero_quat = good[1].copy()
    zero_quat[3:7] = 0.0
    for bad in (nan, inf, zero_quat, good[1][:15], np.concatenate([good[1], [0.5]]), good[1].reshape(2, 8)):
        with pytest.raises(ValueError):
            env.step(bad)
    for a in good[1:]:
        o1, r1, t1, tr1, i1 = env.step(a)
        o2, r2, t2, tr2, i2 = ref.step(a)
        assert o1["agent_pos"].tobytes() == o2["agent_pos"].tobytes()
        assert o1["environment_state"].tobytes() == o2["environment_state"].tobytes()
        assert i1 == i2


def test_stiffness_action_bounds_are_checked():
    env = gym.make("SimpleBimanual/CrateSync-v0", stiffness_action=True)
    env.reset(seed=0)
    a = np.concatenate([env.unwrapped.home(), [1.0, 1.2]])
    with pytest.raises(ValueError, match="β"):
        env.step(a)
    a[-1] = 0.5
    env.step(a)


def test_unknown_config_key_names_the_nearest():
    with pytest.raises(ValueError, match="stiffness_linear_n_per_m"):
        sb.Config.env("CrateSync-v0", controller__stiffness_lineal_n_per_m=400)
    with pytest.raises(ValueError, match="unknown task"):
        sb.Config.env("Crate-v9")


def test_truncated_at_max_steps():
    cfg = sb.Config.env("CrateAsync-v0", env__max_steps=3)
    env = gym.make("SimpleBimanual/CrateAsync-v0", config=cfg)
    env.reset(seed=0)
    home = env.unwrapped.home()
    flags = [env.step(home)[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_judge_log_has_one_verdict_per_finished_episode(tmp_path):
    """The judge's log (what lerobot-eval drops of `info`) holds each finished episode once,
    with its own seed and the verdict `info` gave at truncation, and nothing for an episode
    that has not finished."""
    log = tmp_path / "judge.jsonl"
    cfg = sb.Config.env("CrateSync-v0", env__max_steps=4)
    env = gym.make("SimpleBimanual/CrateSync-v0", config=cfg, judge_log=str(log))
    home = env.unwrapped.home()
    finals = []
    for seed in (11, 12):
        env.reset(seed=seed)
        for _ in range(4):
            *_, truncated, info = env.step(home)
        assert truncated
        finals.append(info)
    env.reset(seed=13)
    env.step(home)  # an episode that is not over writes nothing
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    assert [v["episode_seed"] for v in lines] == [11, 12]
    for v, info in zip(lines, finals):
        assert v["success"] == info["is_success"] and v["failures"] == info["failures"]
        assert abs(v["error_m"] - info["error_m"]) < 1e-12
    # The arms at home never lift the crate: the judge must say so.
    assert all("not_lifted" in v["failures"] for v in lines)


def test_the_studys_handover_succeeds_in_its_environment_within_the_default_episode(root):
    """Handover-v0 is its study's executions: SIMPLe over the study's corrected hand-over
    (results/handover, trial 0: the left arm held until the box is on the centre line)
    places the box within the environment's default episode, with its default sections (the
    study's coupling, GGP and gripper speed). The control: at step 900 (the crates' 30 s,
    which was the hand-over's default too) the box is not yet placed, so an episode that
    short fails the policy that the study judged 25/25."""
    rec = root / "results" / "handover" / "trial_0" / "correction_1_hold_until_placed.csv"
    env = gym.make("SimpleBimanual/Handover-v0")
    policy = sb.SimplePolicyAdapter(env, sb.load_demo(rec))
    obs, _ = env.reset(seed=100000)
    policy.reset()
    at_900, steps, info = None, 0, {}
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        steps += 1
        if steps == 900:
            at_900 = info["is_success"]
        if terminated or truncated:
            break
    assert steps == env.unwrapped.max_steps > 900
    assert at_900 is False
    assert info["is_success"], info
    assert info["error_m"] < 0.05


def test_a_scene_lives_as_long_as_an_environment_uses_it():
    """Each distinct scene is compiled once and shared, and freed with the last environment,
    episode or renderer that uses it: a process that makes many configurations does not keep
    every model (about 1.4 MB each) for its life."""
    import gc

    from simple_bimanual import _core

    def make(mass_kg):
        return gym.make("SimpleBimanual/CrateSync-v0", sets=[f"scene.crate.mass_kg={mass_kg}"],
                        obs_type="pixels_agent_pos", observation_width=32, observation_height=24,
                        disable_env_checker=True)

    # A render drops the renderers of scenes nobody else holds (other tests' leftovers).
    gc.collect()
    first = make(1.5)
    first.reset(seed=0)
    base = _core.live_models()
    envs = [make(1.5 + 0.1 * k) for k in range(5)]
    for e in envs:
        e.reset(seed=0)
    # Four new scenes: the first configuration's is shared with `first`.
    assert _core.live_models() == base + 4
    del envs, e
    gc.collect()
    # Their renderers still hold the four until the next render, which drops them.
    first.reset(seed=1)
    assert _core.live_models() == base
