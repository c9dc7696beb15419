"""The pre- and post-processors of the policy type ``simple``: lerobot's defaults with every
feature left unnormalised (``SimpleConfig.normalization_mapping``)."""

from __future__ import annotations

from lerobot.processor import make_default_pre_post_processors

from .configuration_simple import SimpleConfig


def make_simple_pre_post_processors(config: SimpleConfig, dataset_stats=None):
    return make_default_pre_post_processors(config, dataset_stats, normalizer_device=config.device)
