"""The policy type ``simple``: SIMPLe's GGP per arm over a recording, as a lerobot policy."""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

import simple_bimanual as sb
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.policies.pretrained import PreTrainedPolicy

from .configuration_simple import SimpleConfig


class SimplePolicy(PreTrainedPolicy):
    """One SIMPLe policy per environment of the batch, each reset with its episode."""

    config_class = SimpleConfig
    name = "simple"

    def __init__(self, config: SimpleConfig, dataset_stats=None, **kwargs):
        super().__init__(config)
        self.config = config
        recording = Path(config.recording)
        if not recording.is_absolute() and getattr(config, "pretrained_path", None):
            recording = Path(config.pretrained_path) / recording
        self._recording = recording
        self._policies: list = []
        # A parameter-free module still needs a device for lerobot's `.to(device)`.
        self.register_buffer("_anchor", torch.zeros(1))

    def _make(self):
        env = gym.make(f"SimpleBimanual/{self.config.task}", sets=list(self.config.sets))
        demo = sb.load_demo(self._recording)
        policy = sb.SimplePolicyAdapter(env, demo)
        env.close()
        return policy

    def get_optim_params(self) -> dict:
        return {}

    def reset(self):
        for p in self._policies:
            p.reset()

    def forward(self, batch):
        raise NotImplementedError("SIMPLe is not trained by gradient descent: its recording is its training")

    def predict_action_chunk(self, batch, **kwargs):
        return self.select_action(batch).unsqueeze(1)

    @torch.no_grad()
    def select_action(self, batch, **kwargs):
        state = batch["observation.state"].detach().cpu().numpy().astype(np.float64)
        if state.ndim == 1:
            state = state[None, :]
        while len(self._policies) < state.shape[0]:
            self._policies.append(self._make())
        out = [self._policies[i]({"agent_pos": state[i]}) for i in range(state.shape[0])]
        return torch.as_tensor(np.stack(out), dtype=torch.float32)


def make_checkpoint(recording_csv: Path, task: str, out: Path, sets: list[str] | None = None) -> Path:
    """A folder ``lerobot-eval --policy.path`` loads: SIMPLe over ``recording_csv`` in ``task``."""
    from lerobot.policies.factory import make_pre_post_processors

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(recording_csv, out / "recording.csv")
    cfg = SimpleConfig(recording="recording.csv", task=task, sets=list(sets or []), device="cpu")
    cfg.input_features = {
        "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(16,)),
        "observation.environment_state": PolicyFeature(type=FeatureType.ENV, shape=(7,)),
    }
    cfg.output_features = {"action": PolicyFeature(type=FeatureType.ACTION, shape=(16,))}
    policy = SimplePolicy(cfg)
    policy.save_pretrained(out)
    pre, post = make_pre_post_processors(cfg)
    pre.save_pretrained(out)
    post.save_pretrained(out)
    return out
