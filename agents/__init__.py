"""Policies for objnav_env, chosen by name from :data:`POLICIES`."""

from objnav_env.agents import frontier_explorer as _frontier  # noqa: F401  (registers "frontier")
from objnav_env.agents import shortest_path as _shortest_path  # noqa: F401  (registers "shortest_path")
from objnav_env.agents.base import POLICIES, Policy
from objnav_env.agents.ppo import policy as _ppo  # noqa: F401  (registers "ppo")

__all__ = ["POLICIES", "Policy"]
