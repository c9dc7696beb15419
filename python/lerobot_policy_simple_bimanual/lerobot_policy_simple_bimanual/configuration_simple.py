"""The configuration of lerobot's policy type ``simple`` (SIMPLe)."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.optim.optimizers import AdamConfig

try:  # lerobot >= 0.5
    from lerobot.configs import NormalizationMode
except ImportError:  # lerobot 0.4
    from lerobot.configs.types import NormalizationMode


@PreTrainedConfig.register_subclass("simple")
@dataclass
class SimpleConfig(PreTrainedConfig):
    """SIMPLe over ``recording`` (a file in the checkpoint folder, or a path), acting in
    ``task`` configured with ``sets`` (the ``policy`` section's GGP parameters, ...)."""

    recording: str = "recording.csv"
    task: str = "CrateSync-v0"
    sets: list[str] = field(default_factory=list)
    # Nothing is normalised: SIMPLe reads the tool pose in world units.
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.IDENTITY,
            "ENV": NormalizationMode.IDENTITY,
            "ACTION": NormalizationMode.IDENTITY,
        }
    )

    def get_optimizer_preset(self) -> AdamConfig:
        return AdamConfig(lr=0.0)

    def get_scheduler_preset(self):
        return None

    def validate_features(self) -> None:
        if "observation.state" not in self.input_features:
            raise ValueError("SIMPLe needs observation.state (the tool poses) among the inputs")

    @property
    def observation_delta_indices(self) -> None:
        return None

    @property
    def action_delta_indices(self) -> None:
        return None

    @property
    def reward_delta_indices(self) -> None:
        return None
