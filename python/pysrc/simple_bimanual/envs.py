"""The dual-arm tasks as Gymnasium environments, shaped like gym-aloha.

``gymnasium.make("SimpleBimanual/CrateSync-v0")`` (§V-B: the crate on its support),
``CrateAsync-v0`` (§V-A: the crate on the table) and ``Handover-v0`` (§V-C), each its study's
executions (the study's GGP, controller and execution sections: the arms coupled, the grippers
at the Franka Hand's speed).

* Observation (a dict): ``agent_pos`` (16: per arm, left then right, the tool position, m, its
  quaternion w, x, y, z and the measured gripper width, m, 0 for a plate; the pose the
  controller read at the start of the last 1 ms cycle), ``environment_state`` (7: the object's
  position and quaternion), and with ``obs_type="pixels_agent_pos"`` ``pixels`` (a dict of
  ``height × width × 3`` uint8 images per camera, from the headless EGL renderer).
  Quaternions are kept in one hemisphere over an episode (the first with w ≥ 0).
* Action: the attractor of each arm for the next policy step (16: position, quaternion,
  gripper width; world frame, SI units) at ``policy.rate_hz`` (30 Hz). Inside ``step`` the
  1 kHz safe impedance law runs with its saturation (eq. 9, 14), torque limits and the
  coupling (eq. 16–17). With ``stiffness_action=True`` two more numbers give
  each arm's stiffness factor β ∈ [0, 1] (eq. 15), which SIMPLe sets from its uncertainty.
* ``info["is_success"]``: the task's judge (``TaskJudge``) as if the run ended now; reward
  1.0 while it would succeed, else 0.0. Episodes are truncated at ``env.max_steps`` (900 for
  the crates, 1800 for the hand-over).
* ``reset(seed=...)``: the object is put down within the scene's ``start_jitter_m`` from the
  seed, and the arms are brought to their home poses (``options={"start": pose16}`` brings
  them elsewhere); the same seed gives the same bytes.
"""

from __future__ import annotations

import json
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from .config import Config

TASKS = ("CrateSync-v0", "CrateAsync-v0", "Handover-v0")
NAMESPACE = "SimpleBimanual"

# Bounds of the action space: the dual-arm workspace with a margin (world frame, m), unit
# quaternion components, the Panda hand's opening (0–0.08 m) and β.
_POS_LOW, _POS_HIGH = np.array([-0.5, -1.5, -0.5]), np.array([1.5, 1.5, 1.5])


def _bounds(stiffness_action: bool) -> tuple[np.ndarray, np.ndarray]:
    arm_low = np.concatenate([_POS_LOW, -np.ones(4), [0.0]])
    arm_high = np.concatenate([_POS_HIGH, np.ones(4), [0.08]])
    low, high = np.concatenate([arm_low, arm_low]), np.concatenate([arm_high, arm_high])
    if stiffness_action:
        low, high = np.concatenate([low, [0.0, 0.0]]), np.concatenate([high, [1.0, 1.0]])
    return low, high


class SimpleBimanualEnv(gym.Env):
    """One dual-arm task of simple-bimanual (see the module's doc)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        task: str = "CrateSync-v0",
        obs_type: str = "state",
        render_mode: Optional[str] = None,
        config: Optional[Config] = None,
        stiffness_action: bool = False,
        cameras: Optional[list[str]] = None,
        observation_width: Optional[int] = None,
        observation_height: Optional[int] = None,
        max_steps: Optional[int] = None,
        sets: Optional[list[str]] = None,
        judge_log: Optional[str] = None,
    ):
        if obs_type not in ("state", "pixels_agent_pos"):
            raise ValueError(f'obs_type is "state" or "pixels_agent_pos", not {obs_type!r}')
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode is None or "rgb_array", not {render_mode!r}')
        self.task = task
        self.config = config if config is not None else Config.env(task)
        if self.config.kind != "env":
            raise ValueError(f"config is an environment's (Config.env), not {self.config!r}")
        sets = list(self.config.sets) + [str(s) for s in (sets or [])]
        if observation_width is not None:
            sets.append(f"env.width_px={int(observation_width)}")
        if observation_height is not None:
            sets.append(f"env.height_px={int(observation_height)}")
        if max_steps is not None:
            sets.append(f"env.max_steps={int(max_steps)}")
        self._core = _core.TaskEnv(task, self.config.files, sets)
        self.max_steps, rate_hz, self.width, self.height, camera = self._core.settings()
        # What lerobot-eval reads of an environment: its instruction and episode length.
        self.task_description = self._core.task()[2]
        self._max_episode_steps = self.max_steps
        # An int where it is one: video writers (PyAV, in lerobot-eval) take no float rate.
        fps = int(rate_hz) if float(rate_hz).is_integer() else rate_hz
        self.metadata = {**self.metadata, "render_fps": fps}
        self.cameras = list(cameras) if cameras else [camera]
        self.obs_type, self.render_mode = obs_type, render_mode
        self.stiffness_action = stiffness_action
        low, high = _bounds(stiffness_action)
        self.action_space = spaces.Box(low=low, high=high, dtype=np.float64)
        obs = {
            "agent_pos": spaces.Box(-np.inf, np.inf, shape=(16,), dtype=np.float64),
            "environment_state": spaces.Box(-np.inf, np.inf, shape=(7,), dtype=np.float64),
        }
        if obs_type == "pixels_agent_pos":
            img = spaces.Box(0, 255, shape=(self.height, self.width, 3), dtype=np.uint8)
            obs["pixels"] = spaces.Dict({c: img for c in self.cameras})
        self.observation_space = spaces.Dict(obs)
        self._started = False
        # Where each episode's verdict goes, one JSON line at its truncation (the episode's
        # seed, success, the judge's failure names and the object's error, m): what a
        # vector env's autoreset and lerobot-eval keep of `info` is the success flag alone.
        self.judge_log = judge_log
        self._episode_seed: Optional[int] = None

    def _obs(self) -> dict:
        o = {"agent_pos": self._core.agent_pos(), "environment_state": self._core.environment_state()}
        if self.obs_type == "pixels_agent_pos":
            o["pixels"] = {c: self._core.render(c, self.width, self.height) for c in self.cameras}
        return o

    def _info(self, raw: dict) -> dict:
        raw = dict(raw)
        raw["is_success"] = bool(raw["is_success"])
        return raw

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**63))
        if episode_seed < 0:
            raise ValueError(f"seed must be non-negative, not {seed}")
        start = None
        if options and options.get("start") is not None:
            start = np.asarray(options["start"], dtype=np.float64)
            if start.shape != (16,):
                raise ValueError(f"options['start'] is 16 numbers (the action layout), not shape {start.shape}")
        self.settled = self._core.reset(episode_seed, start)
        self._episode_seed = episode_seed
        self._started = True
        return self._obs(), self._info(self._core.info())

    def step(self, action: Any):
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        n = self.action_space.shape[0]
        if a.shape != (n,):
            raise ValueError(f"an action is {n} numbers, not shape {a.shape}")
        info = self._info(self._core.step(np.ascontiguousarray(a)))
        reward = 1.0 if info["is_success"] else 0.0
        if self.judge_log is not None and info["truncated"]:
            verdict = {"episode_seed": self._episode_seed, "success": info["is_success"],
                       "failures": str(info["failures"]), "error_m": float(info["error_m"])}
            with open(self.judge_log, "a") as f:
                f.write(json.dumps(verdict) + "\n")
        return self._obs(), reward, False, bool(info["truncated"]), info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before render()")
        return self._core.render(self.cameras[0], self.width, self.height)

    # Beside Gymnasium's API: what a SIMPLe policy and the tests need.
    def bases(self) -> np.ndarray:
        """The arms' base frames (2 × 7: position, quaternion), the frames of demonstrations."""
        return self._core.bases()

    def home(self) -> np.ndarray:
        """The task's home poses (where its demonstrations start), in the action layout."""
        return self._core.home()

    def scene_xml(self) -> str:
        """The scene as MJCF, for ``simple execute`` or ``mujoco``."""
        return self._core.scene_xml()

    def config_toml(self) -> str:
        """The resolved configuration (every key with its value)."""
        return self._core.config_toml()

    def sim_time(self) -> float:
        """Simulation time, s, the approach included (a ``trajectory.csv``'s ``t_s``)."""
        return self._core.sim_time()

    def step_many(self, actions: np.ndarray) -> dict:
        """Steps every row of ``actions`` inside Rust (no Python between steps): the same
        steps as ``step``, for measuring the boundary's cost. Returns the last info."""
        a = np.ascontiguousarray(np.asarray(actions, dtype=np.float64))
        if a.ndim != 2 or a.shape[1] != self.action_space.shape[0]:
            raise ValueError(f"actions is n × {self.action_space.shape[0]}, not shape {a.shape}")
        return self._info(self._core.step_many(a))


def register_envs() -> None:
    """Registers ``SimpleBimanual/<task>`` for every task (done on import)."""
    for task in TASKS:
        env_id = f"{NAMESPACE}/{task}"
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="simple_bimanual.envs:SimpleBimanualEnv",
                kwargs={"task": task},
                nondeterministic=False,
            )
