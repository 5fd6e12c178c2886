"""Policies for objnav_env, chosen by name from :data:`POLICIES`."""

from agents import frontier as _frontier  # noqa: F401  (registers "frontier")
from agents import shortest_path as _shortest_path  # noqa: F401  (registers "shortest_path")
from agents.base import POLICIES, Policy
from agents.ppo import policy as _ppo  # noqa: F401  (registers "ppo")

__all__ = ["POLICIES", "Policy"]
