"""Frontier exploration: classical, non-learned search policies (Yamauchi 1997).

Both drive to the waypoints of a planner that reads the env's own map only (never the
navigation grid or the episode's goals), turning in place to look around where there is
no waypoint:

- ``frontier``: :class:`~objnav_env.mapping.frontier_planner.FrontierPlanner`, which drives to
  any cell the method shows as the target (and, if the found rule refuses it, stays
  there until the step limit);
- ``frontier_verify``: :class:`~objnav_env.mapping.verifying_planner.VerifyingPlanner`, which
  reads the method's belief: it drives to accepted targets, verifies candidates from new
  view points within a step budget, then gives up on those still refused and explores on;
- ``frontier_found``: the verifying explorer with a learned found decision
  (:class:`~objnav_env.agents.found_decision.LearnedFoundPlanner`): a model fitted on training
  apartments decides which target clusters to accept, and the policy raises the found
  decision itself (an env made with ``found_decision="policy"``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from objnav_env.agents import control
from objnav_env.agents.base import POLICIES, Policy, unwrap
from objnav_env.agents.found_decision import (
    LearnedFoundPlanner,
    default_found_model,
    env_found_model,
    found_model_path,
)
from objnav_env.mapping.frontier_planner import FrontierConfig, FrontierPlanner, Plan, PlannerView
from objnav_env.mapping.verifying_planner import VerifyConfig, VerifyingPlanner
from objnav_env.task.robot import FoundAction


class WaypointPlanner(Protocol):
    """A planner a :class:`FrontierExplorer` follows (called once per env step)."""

    def reset(self) -> None: ...

    def step(self, view: PlannerView) -> Plan: ...


class FrontierExplorer(Policy):
    """Follows a planner's waypoints with the env's action type.

    Args:
        env: the env it acts in (wrappers allowed); any perception and method.
        planner: the planner to follow.
        with_belief: give the planner the method's belief (the verifying planner needs it).
        heading_tolerance_deg: drive forward only when the waypoint is within this angle.
    """

    def __init__(
        self,
        env: gym.Env,
        planner: WaypointPlanner,
        with_belief: bool = False,
        heading_tolerance_deg: float = 20.0,
    ) -> None:
        self.env = unwrap(env)
        self.planner = planner
        self.with_belief = with_belief
        self.tolerance = np.deg2rad(heading_tolerance_deg)
        self.last_plan: Plan | None = None

    def reset(self) -> None:
        self.planner.reset()

    def episode_summary(self) -> dict[str, int]:
        """The planner's counts over the episode (the verifying planner's candidates), or {}."""
        summary = getattr(self.planner, "summary", None)
        return summary() if callable(summary) else {}

    def act(self, observation: dict[str, Any]) -> Any:
        del observation  # reads the env's map, which is what the observation is made from
        env = self.env
        config = env.config.robot
        turn = np.deg2rad(config.max_angular_speed_deg * config.step_duration)
        plan = self.last_plan = self.planner.step(env.planner_view(with_belief=self.with_belief))
        if (
            isinstance(env.actions, FoundAction)
            and isinstance(self.planner, LearnedFoundPlanner)
            and self.planner.found_now
        ):
            return env.actions.found()
        pose = env.pose
        if plan.waypoint is None:
            if plan.look_at is not None:  # face what is being verified
                return control.command(
                    env.actions, config, control.heading_error(pose, plan.look_at), 0.0
                )
            return control.command(
                env.actions, config, turn, 0.0
            )  # look around / nothing reachable
        error = control.heading_error(pose, plan.waypoint)
        if abs(error) >= self.tolerance:
            return control.command(env.actions, config, error, 0.0)
        distance = float(np.hypot(plan.waypoint[0] - pose.x, plan.waypoint[1] - pose.y))
        return control.command(env.actions, config, error, distance)


@POLICIES.register("frontier")
class PlainFrontierExplorer(FrontierExplorer):
    """The plain frontier explorer; ``planner``: :class:`FrontierConfig` fields."""

    def __init__(self, env: gym.Env, heading_tolerance_deg: float = 20.0, **planner: Any) -> None:
        super().__init__(
            env,
            FrontierPlanner(FrontierConfig(**planner)),
            heading_tolerance_deg=heading_tolerance_deg,
        )


@POLICIES.register("frontier_verify")
class VerifyingFrontierExplorer(FrontierExplorer):
    """The uncertainty-aware explorer; ``verify``: :class:`VerifyConfig` fields,
    ``planner``: :class:`FrontierConfig` fields."""

    def __init__(
        self,
        env: gym.Env,
        heading_tolerance_deg: float = 20.0,
        verify: dict[str, Any] | None = None,
        **planner: Any,
    ) -> None:
        planner_ = VerifyingPlanner(FrontierConfig(**planner), VerifyConfig(**(verify or {})))
        super().__init__(
            env, planner_, with_belief=True, heading_tolerance_deg=heading_tolerance_deg
        )


@POLICIES.register("frontier_found")
class LearnedFoundExplorer(FrontierExplorer):
    """The verifying explorer with a learned found decision; ``checkpoint``: a shipped found
    model's name or a JSON path (default: the one fitted for the env's perception, method and
    tuning, ``agents/found/<perception>_<method>[.<tuning>].json``)."""

    checkpoint_kind = "found model (name or .json)"

    def __init__(
        self,
        env: gym.Env,
        checkpoint: str | None = None,
        heading_tolerance_deg: float = 20.0,
        verify: dict[str, Any] | None = None,
        **planner: Any,
    ) -> None:
        found = env_found_model(env, checkpoint)
        verifying = VerifyingPlanner(FrontierConfig(**planner), VerifyConfig(**(verify or {})))
        learned = LearnedFoundPlanner(
            verifying, found, merge_distance=verifying.verify.merge_distance
        )
        super().__init__(
            env, learned, with_belief=True, heading_tolerance_deg=heading_tolerance_deg
        )

    @classmethod
    def env_options(cls, **policy_kwargs: Any) -> dict[str, Any]:
        del policy_kwargs
        return {"found_decision": "policy"}

    @classmethod
    def checkpoint_for(cls, perception: str, method: str, tuning: str) -> str:
        return default_found_model(perception, method, tuning)

    @classmethod
    def checkpoint_file(cls, checkpoint: str) -> Path | None:
        path = found_model_path(checkpoint)
        return path if path.is_file() else None
