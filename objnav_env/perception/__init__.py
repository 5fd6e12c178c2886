"""Semantic perception models, chosen by name from :data:`PERCEPTION`."""

from objnav_env.perception import ground_truth as _ground_truth  # noqa: F401  (registers "gt")
from objnav_env.perception import noisy as _noisy  # noqa: F401
from objnav_env.perception.base import PERCEPTION, Perception, PerceptionOutput

__all__ = ["PERCEPTION", "Perception", "PerceptionOutput"]
