"""Frontier exploration: a classical, non-learned search policy (Yamauchi 1997).

It drives to the waypoints of :class:`objnav_env.mapping.frontier_planner.FrontierPlanner`, which
plans on the env's own map only (never the navigation grid or the episode's goals), turning
in place to look around where it has no waypoint.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from objnav_env.agents import control
from objnav_env.agents.base import POLICIES, unwrap

from objnav_env.mapping.frontier_planner import FrontierConfig, FrontierPlanner


@POLICIES.register("frontier")
class FrontierExplorer:
    """Explores the nearest frontier until the target is mapped, then drives to it.

    Args:
        env: the env it acts in (wrappers allowed); any perception and aggregator.
        heading_tolerance_deg: drive forward only when the waypoint is within this angle.
        **planner: :class:`~objnav_env.mapping.frontier_planner.FrontierConfig` fields
            (``cell_size``, ``obstacle_margin``, ``lookahead``, ...).
    """

    perception_independent = False

    def __init__(self, env: gym.Env, heading_tolerance_deg: float = 20.0, **planner: Any) -> None:
        self.env = unwrap(env)
        self.tolerance = np.deg2rad(heading_tolerance_deg)
        self.planner = FrontierPlanner(FrontierConfig(**planner))

    def reset(self) -> None:
        self.planner.reset()

    def act(self, observation: dict[str, Any]) -> Any:
        del observation  # reads the env's map, which is what the observation is made from
        env = self.env
        config = env.config.robot
        turn = np.deg2rad(config.max_angular_speed_deg * config.step_duration)
        plan = self.planner.step(env.planner_view())
        if plan.waypoint is None:  # the initial look-around, nothing reachable, or at the goal
            return control.command(env.actions, config, turn, 0.0)
        pose = env.pose
        error = control.heading_error(pose, plan.waypoint)
        if abs(error) >= self.tolerance:
            return control.command(env.actions, config, error, 0.0)
        distance = float(np.hypot(plan.waypoint[0] - pose.x, plan.waypoint[1] - pose.y))
        return control.command(env.actions, config, error, distance)
