# The README's notebook example ("SIMPLe from Python"): fit SIMPLe to the authors' recording,
# run it in the CrateSync-v0 environment, plot what happened. Run from the checkout's root.
import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

import simple_bimanual as sb

demo = sb.load_demo("tests/data/simple-recordings/dual_last.npz")  # the authors' two arms, 30 Hz
cfg = sb.Config.env("CrateSync-v0", policy__lambda_pose_m=0.05)     # keys of --print-config
env = gym.make("SimpleBimanual/CrateSync-v0", config=cfg, stiffness_action=True)
policy = sb.SimplePolicyAdapter(env, demo)                           # a GGP per arm (paper §III)

obs, info = env.reset(seed=0, options=policy.reset_options())        # arms to the demo's start
policy.reset()
rows = []
for step in range(300):                                              # 10 s at 30 Hz
    action = policy(obs)                                             # 16 attractor numbers + β per arm
    obs, reward, terminated, truncated, info = env.step(action)
    s = policy.state()
    rows.append({"t_s": info["t_s"], "left_z_m": obs["agent_pos"][2], "right_z_m": obs["agent_pos"][10],
                 "sigma_left": s["sigma"][0], "sigma_right": s["sigma"][1],
                 "crate_z_m": obs["environment_state"][2], "success": info["is_success"]})
df = pd.DataFrame(rows)
print(info["is_success"], info["failures"], f"{info['error_m']:.3f} m from the target")

fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
df.plot(x="t_s", y=["left_z_m", "right_z_m", "crate_z_m"], ax=ax[0], ylabel="height, m")
df.plot(x="t_s", y=["sigma_left", "sigma_right"], ax=ax[1], ylabel="GGP uncertainty σ")
fig.tight_layout()
fig.savefig("quickstart.png", dpi=80)
