"""lerobot's policy type ``simple``: SIMPLe's GGP policy (simple-bimanual's own, through
``simple_bimanual.SimplePolicyAdapter``'s core) over a recording, run by ``lerobot-eval`` as any
trained policy is. ``make_checkpoint(recording_csv, task, out)`` writes a folder that
``lerobot-eval --policy.path=out`` loads: ``config.json``, an empty ``model.safetensors`` (SIMPLe
has no trained weights: its "training" is the recording), the recording, and identity pre- and
post-processors (SIMPLe reads the pose in world units).

Importing registers the type (lerobot imports every installed ``lerobot_policy_*``)."""

from .configuration_simple import SimpleConfig
from .modeling_simple import SimplePolicy, make_checkpoint

__all__ = ["SimpleConfig", "SimplePolicy", "make_checkpoint"]
