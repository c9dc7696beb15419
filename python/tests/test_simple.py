"""SIMPLe from Python: demonstrations, configurations, `simple execute` in process, and the
SIMPLe policy run through the environment's step loop against `simple execute` of the same
demonstration."""

import subprocess

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import simple_bimanual as sb

# trajectory.csv writes positions and quaternions with 4 decimals (src/execution/log.rs), so
# an identical simulation differs from it by at most half that step; 1e-9 covers the decimal
# representation of the rounded value.
CSV_TOLERANCE = 0.5e-4 + 1e-9


def test_demo_loads_npz_csv_and_run_folder(tmp_path, dual_npz):
    demo = sb.load_demo(dual_npz)
    assert demo.arms() == ["right", "left"] or set(demo.arms()) == {"left", "right"}
    left = demo.arm("left")
    n = len(left["t_s"])
    assert left["pos_m"].shape == (n, 3) and left["quat_wxyz"].shape == (n, 4)
    # 30 Hz: the authors' files store no time.
    assert np.allclose(np.diff(left["t_s"]), 1 / 30)
    assert np.allclose(np.linalg.norm(left["quat_wxyz"], axis=1), 1.0, atol=1e-3)
    csv = tmp_path / "demo.csv"
    demo.write(csv)
    again = sb.load_demo(csv)
    assert np.allclose(again.arm("left")["pos_m"], left["pos_m"], atol=1e-6)
    with pytest.raises(ValueError, match="no_such.csv"):
        sb.load_demo(tmp_path / "no_such.csv")
    with pytest.raises(ValueError, match="executed.csv"):
        sb.load_demo(tmp_path)


def test_config_has_the_study_keys_and_refuses_bad_ones():
    study = sb.Config.study("crate_sync", quick=True)
    env = sb.Config.env("CrateSync-v0")
    # The environment takes the study's sections with the same keys and defaults.
    for key in ("policy.lambda_pose_m", "controller.stiffness_linear_n_per_m", "controller.coupling", "scene.crate.mass_kg"):
        assert env[key] == study[key], key
    assert env["controller.coupling"] is True
    # Each environment is its study's executions: the GGP, controller and execution sections
    # as the study has them (the hand-over's GGP is the authors' code, unlike crate_sync's);
    # the control: a plain session (`simple execute`) is uncoupled by default.
    for task, name in (("CrateAsync-v0", "crate_async"), ("Handover-v0", "handover"), ("CrateSync-v0", "crate_sync")):
        e, st = sb.Config.env(task), sb.Config.study(name, quick=True)
        for key in ("policy.uncertainty", "policy.goal_lookahead", "controller.coupling", "execution.gripper_speed_limited"):
            assert e[key] == st[key], (task, key)
    assert sb.Config.env("Handover-v0")["policy.uncertainty"] != sb.Config.env("CrateSync-v0")["policy.uncertainty"]
    assert sb.Config.session()["controller.coupling"] is False
    assert sb.Config.env("CrateSync-v0", policy__lambda_pose_m=0.04)["policy.lambda_pose_m"] == 0.04
    with pytest.raises(ValueError, match="lambda_pose_m"):
        sb.Config.session(policy__lambda_pose=0.04)
    with pytest.raises(ValueError):
        sb.Config.env("CrateSync-v0", policy__lambda_pose_m="far")


def test_execute_in_process_writes_the_run_and_reads_back(tmp_path, root, dual_npz):
    demo = sb.load_demo(dual_npz)
    run = sb.execute(root / "models" / "dual_panda.xml", demo, demo, coupled=True, out=tmp_path / "run")
    traj = run.trajectory()
    assert {"t_s", "arm", "x_m", "sigma", "beta", "phase"} <= set(traj.columns)
    assert set(traj["arm"]) == {"left", "right"}
    ex = traj[traj["phase"] == "execute"]
    # The arms follow the demonstration: each ends within 5 cm of its demonstration's end
    # (the GGP's attractor is the last sample there; 5 cm is one length scale λ_x = 0.05 m).
    executed = run.executed()
    for arm in ("left", "right"):
        end = demo.arm(arm)["pos_m"][-1]
        assert np.linalg.norm(executed.arm(arm)["pos_m"][-1] - end) < 0.05
    assert (ex["beta"] <= 1.0).all() and (ex["sigma"] >= 0).all()
    safety = run.safety()
    assert len(safety) >= 2
    with pytest.raises(ValueError, match="no_scene.xml"):
        sb.execute(tmp_path / "no_scene.xml", demo, demo, out=tmp_path / "x")


def trajectory_of_execute(simple_bin, tmp_path, scene_xml, demo_path, rows):
    scene = tmp_path / "scene.xml"
    scene.write_text(scene_xml)
    out = tmp_path / "execute"
    subprocess.run(
        [simple_bin, "execute", str(scene), "--demo", f"left={demo_path}", "--demo", f"right={demo_path}",
         "--coupled", "--log-rate", "1000", "--out", str(out)],
        check=True, capture_output=True,
    )
    return pd.read_csv(out / "trajectory.csv")


def test_simple_through_the_env_is_simple_execute(tmp_path, simple_bin, dual_npz):
    """SIMPLe's policy (the library's GGP, through SimplePolicyAdapter) stepped by the
    environment at 30 Hz gives the trajectory `simple execute` logs for the same demonstration
    in the same scene, to within the CSV's rounding, at every step."""
    cfg = sb.Config.env("CrateSync-v0", scene__start_jitter_m=0.0)
    env = gym.make("SimpleBimanual/CrateSync-v0", config=cfg, stiffness_action=True)
    demo = sb.load_demo(dual_npz)
    policy = sb.SimplePolicyAdapter(env, demo)
    steps = 150  # 5 s of the 10 s demonstration
    got = sb.rollout(env, policy, seed=0, steps=steps)
    traj = trajectory_of_execute(simple_bin, tmp_path, env.unwrapped.scene_xml(), dual_npz, steps)
    compared = 0
    for k in range(1, steps + 1):
        t = round(float(got["sim_time_s"][k]), 3)
        rows = traj[(traj["t_s"] - t).abs() < 1e-6]
        if rows.empty:
            break
        for side, arm in ((0, "left"), (1, "right")):
            row = rows[rows["arm"] == arm].iloc[0]
            a = got["agent_pos"][k][8 * side : 8 * side + 7]
            csv_pos = row[["x_m", "y_m", "z_m"]].to_numpy(float)
            csv_q = row[["qw", "qx", "qy", "qz"]].to_numpy(float)
            assert np.abs(a[:3] - csv_pos).max() <= CSV_TOLERANCE, (k, arm, a[:3], csv_pos)
            # trajectory.csv keeps w >= 0; the observation keeps one hemisphere.
            sign = 1.0 if a[3:] @ csv_q >= 0 else -1.0
            assert np.abs(sign * a[3:] - csv_q).max() <= CSV_TOLERANCE, (k, arm)
            # The attractor and β the env was given are the ones execute commanded.
            goal = got["actions"][k - 1][8 * side : 8 * side + 3]
            assert np.abs(goal - row[["goal_x_m", "goal_y_m", "goal_z_m"]].to_numpy(float)).max() <= CSV_TOLERANCE
            assert abs(got["actions"][k - 1][16 + side] - row["beta"]) <= 0.5e-3 + 1e-9
        compared += 1
    assert compared == steps, f"only {compared} of {steps} steps were in trajectory.csv"
    # The arms moved (the comparison is not of two arms standing still).
    travel = np.linalg.norm(got["agent_pos"][-1][:3] - got["agent_pos"][0][:3])
    assert travel > 0.05, travel


def test_simple_without_the_coupling_is_not_execute(tmp_path, simple_bin, dual_npz):
    """The control of the test above: the same policy in the environment with the coupling
    (eq. 16–17) switched off departs from `simple execute --coupled` by more than the
    tolerance, so that comparison can fail."""
    cfg = sb.Config.env("CrateSync-v0", scene__start_jitter_m=0.0, controller__coupling=False)
    env = gym.make("SimpleBimanual/CrateSync-v0", config=cfg, stiffness_action=True)
    policy = sb.SimplePolicyAdapter(env, sb.load_demo(dual_npz))
    steps = 150
    got = sb.rollout(env, policy, seed=0, steps=steps)
    traj = trajectory_of_execute(simple_bin, tmp_path, env.unwrapped.scene_xml(), dual_npz, steps)
    worst = 0.0
    for k in range(1, steps + 1):
        t = round(float(got["sim_time_s"][k]), 3)
        rows = traj[(traj["t_s"] - t).abs() < 1e-6]
        for side, arm in ((0, "left"), (1, "right")):
            row = rows[rows["arm"] == arm]
            if not row.empty:
                pos = row[["x_m", "y_m", "z_m"]].to_numpy(float)[0]
                worst = max(worst, np.abs(got["agent_pos"][k][8 * side : 8 * side + 3] - pos).max())
    assert worst > 10 * CSV_TOLERANCE, worst


def test_a_learned_policy_runs_through_the_same_loop():
    """Any callable from observation to action runs in the same loop and is judged by the same
    judge: here one that holds the home poses (it never lifts the crate, so it fails)."""
    env = gym.make("SimpleBimanual/CrateAsync-v0", config=sb.Config.env("CrateAsync-v0", env__max_steps=30))
    home = env.unwrapped.home()
    out = sb.rollout(env, lambda obs: home, seed=1)
    assert len(out["actions"]) == 30
    assert out["info"]["is_success"] is False
    assert "not_lifted" in out["info"]["failures"]


def study_policy(root, name):
    found = sorted((root / "results" / "crate_sync" / "trial_0").glob(name))
    if not found:
        pytest.skip(f"results/crate_sync/trial_0/{name} is not there (rerun simple reproduce)")
    return sb.load_demo(found[0])


def test_the_studys_corrected_policy_succeeds_in_the_env_and_its_demonstration_fails(root):
    """The environment judges as the study does: crate_sync's final policy of trial 0 (its
    correction round's recording, which the study's executions run on the crate's support)
    succeeds in CrateSync-v0, and the uncorrected table demonstration, the study's negative
    control, fails there."""
    corrected = study_policy(root, "correction_1_*.csv")
    original = study_policy(root, "demo_both.csv")
    outcomes = {}
    for name, demo in (("corrected", corrected), ("original", original)):
        env = gym.make("SimpleBimanual/CrateSync-v0", stiffness_action=True, max_steps=600)
        out = sb.rollout(env, sb.SimplePolicyAdapter(env, demo), seed=1)
        outcomes[name] = out["info"]
    assert outcomes["corrected"]["is_success"], outcomes["corrected"]
    # The study's criterion: within 5 cm of the target.
    assert outcomes["corrected"]["error_m"] < 0.05
    assert not outcomes["original"]["is_success"], outcomes["original"]


def test_run_study_writes_the_studys_tables(tmp_path):
    """`run_study` is `simple run`: the vector-field study's table, where (paper Fig. 3) the
    GP's field fades away from the demonstration while the GGP's keeps pointing back."""
    res = sb.run_study("vector_fields", tmp_path / "vf", quick=True)
    field = res.table("field.csv")
    demo = res.table("demo.csv")
    gp, ggp = field[field["field"] == "gp"], field[field["field"] == "ggp"]
    # The grid point farthest from every demonstration sample.
    d = np.min(np.hypot(gp["x"].to_numpy()[:, None] - demo["x"].to_numpy()[None, :],
                        gp["y"].to_numpy()[:, None] - demo["y"].to_numpy()[None, :]), axis=1)
    far = int(np.argmax(d))
    speed = lambda t: float(np.hypot(t["u"].iloc[far], t["v"].iloc[far]))
    assert speed(gp) < 0.01 * speed(ggp), (speed(gp), speed(ggp))
    with pytest.raises(ValueError, match="lambda_pose_m"):
        sb.run_study("crate_sync", tmp_path / "x", config=sb.Config.study("crate_sync", quick=True).with_sets({"policy.lambda_pose": 1.0}))
