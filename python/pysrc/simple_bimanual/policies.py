"""SIMPLe as a policy of the environments (``SimplePolicyAdapter``) and one step loop
(``rollout``) that runs it or any other policy (a callable from observation to action, such
as a LeRobot policy's wrapper) through the same ``step`` and judge."""

from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np

from . import _core
from .config import Config


class SimplePolicyAdapter:
    """SIMPLe's pose + time-belief GGP per arm (paper §III) over ``demo``, acting in ``env``:
    each call maps an observation to the action (the GGP's goal, its orientation and gripper
    label; and each arm's β from σ, eq. 15, when the environment takes it:
    ``stiffness_action=True``). ``arms`` limits the policy to some arms of the demonstration;
    an arm without one holds where it is. The GGP's parameters are the ``policy`` section of
    ``config`` (the environment's by default)."""

    def __init__(self, env, demo: _core.Demo, arms: Optional[list[str]] = None, config: Optional[Config] = None):
        base = env.unwrapped
        cfg = config if config is not None else base.config
        self._env = base
        self._policy = _core.SimplePolicy(demo, base.bases(), base.task, cfg.files, cfg.sets, arms)
        self.demo = demo

    def reset_options(self) -> dict:
        """``reset`` options that bring the arms to where the demonstrations start (an arm
        without a policy to its home pose), as ``simple execute``'s approach does."""
        start = self._env.home().copy()
        for k, pose in enumerate(self._policy.start_pose()):
            if pose is not None:
                start[8 * k : 8 * k + 8] = pose
        return {"start": start}

    def reset(self) -> None:
        """Back to the start of the demonstrations (call after the environment's reset)."""
        self._policy.reset()

    def __call__(self, obs: dict) -> np.ndarray:
        action = self._policy.act(np.ascontiguousarray(obs["agent_pos"], dtype=np.float64))
        return action if self._env.stiffness_action else action[:16]

    def state(self) -> dict:
        """The last step's σ, β, time belief and node per arm."""
        return self._policy.state()


def rollout(
    env,
    policy: Callable[[dict], Any],
    *,
    seed: int = 0,
    steps: Optional[int] = None,
    options: Optional[dict] = None,
) -> dict:
    """Runs ``policy`` in ``env`` from ``reset(seed=seed)`` for ``steps`` steps (until the
    episode ends by default). A policy with ``reset_options()`` (SIMPLe) chooses where the
    arms start unless ``options`` is given, and one with ``reset()`` is reset after the
    environment. Returns the observations' ``agent_pos`` and ``environment_state`` (one row per
    step, the reset's first), the actions, ``sim_time_s``, the rewards and the last info."""
    if options is None and hasattr(policy, "reset_options"):
        options = policy.reset_options()
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    agent, state, actions, times, rewards = [obs["agent_pos"]], [obs["environment_state"]], [], [env.unwrapped.sim_time()], []
    n = 0
    while steps is None or n < steps:
        a = np.asarray(policy(obs))
        obs, reward, terminated, truncated, info = env.step(a)
        agent.append(obs["agent_pos"])
        state.append(obs["environment_state"])
        actions.append(a)
        times.append(env.unwrapped.sim_time())
        rewards.append(reward)
        n += 1
        if terminated or truncated:
            break
    return {
        "agent_pos": np.array(agent),
        "environment_state": np.array(state),
        "actions": np.array(actions),
        "sim_time_s": np.array(times),
        "rewards": np.array(rewards),
        "info": info,
    }
