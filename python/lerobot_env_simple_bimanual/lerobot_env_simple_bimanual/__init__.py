"""lerobot's environment type ``simple_bimanual``: simple-bimanual's dual-arm tasks
(``SimpleBimanual/CrateSync-v0``, ``CrateAsync-v0``, ``Handover-v0``) for ``lerobot-eval``.

Registering happens on import, which lerobot does for every installed ``lerobot_env_*``
distribution (``register_third_party_plugins``, lerobot >= 0.5). Features as in gym-aloha:
``agent_pos`` → ``observation.state`` (16), ``environment_state`` →
``observation.environment_state`` (7), ``pixels/<camera>`` → ``observation.images.<camera>``
(with ``obs_type=pixels_agent_pos``), ``action`` (16).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.envs.configs import EnvConfig

try:  # lerobot >= 0.5
    from lerobot.configs import FeatureType, PolicyFeature
except ImportError:  # lerobot 0.4
    from lerobot.configs.types import FeatureType, PolicyFeature

ACTION = "action"
OBS_STATE = "observation.state"
OBS_ENV_STATE = "observation.environment_state"
OBS_IMAGES = "observation.images"


@EnvConfig.register_subclass("simple_bimanual")
@dataclass
class SimpleBimanualEnvConfig(EnvConfig):
    """One of simple-bimanual's tasks; ``episode_length`` policy steps at ``fps`` (30 Hz), by
    default the task's (``env.max_steps``: 900 for the crates, 1800 for Handover-v0)."""

    task: str | None = "CrateSync-v0"
    fps: int = 30
    episode_length: int | None = None
    obs_type: str = "state"
    render_mode: str = "rgb_array"
    camera: str = "front"
    observation_width: int = 320
    observation_height: int = 240
    features: dict[str, PolicyFeature] = field(
        default_factory=lambda: {ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(16,))}
    )
    features_map: dict[str, str] = field(default_factory=dict)
    # ``KEY=VALUE`` settings of the task's configuration, e.g. ``scene.start_jitter_m=0.03``
    # (``--env.sets='["scene.start_jitter_m=0.03"]'``): the benchmark's wide spread.
    sets: list[str] = field(default_factory=list)
    # A file that gets one JSON line per finished episode: its seed, success, the judge's
    # failure names and the object's error (``SimpleBimanualEnv``'s ``judge_log``).
    judge_log: str | None = None

    def __post_init__(self):
        if self.episode_length is None:
            import simple_bimanual

            self.episode_length = int(simple_bimanual.Config.env(self.task or "CrateSync-v0")["env.max_steps"])
        self.features["agent_pos"] = PolicyFeature(type=FeatureType.STATE, shape=(16,))
        self.features["environment_state"] = PolicyFeature(type=FeatureType.ENV, shape=(7,))
        self.features_map.update(
            {ACTION: ACTION, "agent_pos": OBS_STATE, "environment_state": OBS_ENV_STATE}
        )
        if self.obs_type == "pixels_agent_pos":
            key = f"pixels/{self.camera}"
            self.features[key] = PolicyFeature(
                type=FeatureType.VISUAL, shape=(self.observation_height, self.observation_width, 3)
            )
            self.features_map[key] = f"{OBS_IMAGES}.{self.camera}"

    @property
    def package_name(self) -> str:
        # Importing it registers the Gymnasium ids.
        return "simple_bimanual"

    @property
    def gym_id(self) -> str:
        return f"SimpleBimanual/{self.task}"

    @property
    def gym_kwargs(self) -> dict:
        return {
            "obs_type": self.obs_type,
            "render_mode": self.render_mode,
            "max_steps": self.episode_length,
            "cameras": [self.camera],
            "observation_width": self.observation_width,
            "observation_height": self.observation_height,
            "max_episode_steps": self.episode_length,
            "sets": list(self.sets),
            "judge_log": self.judge_log,
        }
