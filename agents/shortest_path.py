"""The shortest-path expert: drives to the nearest view point of the target category.

It is privileged: it reads the env's navigation grid and the episode's goals. It
plans on the grid's *navigable* cells (clearance with a safety margin), follows the
steepest descent of the geodesic distance with a 0.5 m look-ahead, and at the goal
turns towards the nearest goal instance so that the map can see it (the found
decision itself is the aggregator's).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from agents.base import POLICIES, unwrap
from objnav_env.robot import ContinuousAction, DiscreteAction
from objnav_env.task import goal_distance_field

_OFFSETS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


@POLICIES.register("shortest_path")
class ShortestPathExpert:
    """Privileged geodesic path follower.

    Args:
        env: the env it acts in (wrappers allowed).
        lookahead: distance along the path to aim at, metres.
        heading_tolerance_deg: drive forward only when the waypoint is within this angle.
    """

    def __init__(self, env: gym.Env, lookahead: float = 0.5, heading_tolerance_deg: float = 20.0) -> None:
        self.env = unwrap(env)
        self.lookahead = lookahead
        self.tolerance = np.deg2rad(heading_tolerance_deg)
        self._field: np.ndarray | None = None
        self._key: tuple[str, str] | None = None

    def reset(self) -> None:
        env = self.env
        key = (env.task.episode.scene, env.task.episode.target)
        if key != self._key:
            grid = env.assets.grid
            self._field = goal_distance_field(grid, env.task.goals, traversable=grid.navigable)
            self._key = key

    def _waypoint(self, rc: np.ndarray) -> np.ndarray | None:
        """Walk down the planning field from ``rc``; None when already at a goal."""
        field = self._field
        grid = self.env.assets.grid
        if not grid.in_bounds(rc) or not np.isfinite(field[rc[0], rc[1]]):
            field = self.env.task.distance_field  # off the planning cells: use the free-space field
        if not grid.in_bounds(rc) or not np.isfinite(field[rc[0], rc[1]]):
            return None
        current = rc.copy()
        steps = max(1, int(self.lookahead / grid.cell_size))
        for _ in range(steps):
            neighbours = current + _OFFSETS
            ok = grid.in_bounds(neighbours)
            neighbours = neighbours[ok]
            values = field[neighbours[:, 0], neighbours[:, 1]]
            best = int(np.argmin(values))
            if not values[best] < field[current[0], current[1]]:
                break
            current = neighbours[best]
        if np.array_equal(current, rc):
            return None
        return grid.cell_to_world(current)

    def _face_goal(self, x: float, y: float) -> np.ndarray:
        goals = self.env.task.goals
        centres = np.array([g.position[:2] for g in goals])
        nearest = centres[np.argmin(np.hypot(*(centres - (x, y)).T))]
        return nearest

    def act(self, observation: dict[str, Any]) -> Any:
        del observation  # privileged: reads the env instead
        if self._field is None:
            self.reset()
        env = self.env
        pose = env.pose
        grid = env.assets.grid
        rc = grid.world_to_cell(np.array([pose.x, pose.y]))
        waypoint = self._waypoint(rc)
        arrived = waypoint is None
        aim = self._face_goal(pose.x, pose.y) if arrived else waypoint
        error = _wrap(float(np.arctan2(aim[1] - pose.y, aim[0] - pose.x)) - pose.yaw)
        if arrived and abs(error) < np.deg2rad(10):
            error = np.deg2rad(30)  # facing the goal but not found yet: look around
        distance = 0.0 if arrived else float(np.hypot(aim[0] - pose.x, aim[1] - pose.y))
        return self._command(error, distance if abs(error) < self.tolerance else 0.0)

    def _command(self, heading_error: float, distance: float) -> Any:
        config = self.env.config.robot
        actions = self.env.actions
        if isinstance(actions, DiscreteAction):
            if distance > 0 and abs(heading_error) < np.deg2rad(config.turn_angle_deg) / 2:
                return DiscreteAction.FORWARD
            return DiscreteAction.TURN_LEFT if heading_error > 0 else DiscreteAction.TURN_RIGHT
        assert isinstance(actions, ContinuousAction)
        max_turn = np.deg2rad(config.max_angular_speed_deg) * config.step_duration
        max_distance = config.max_linear_speed * config.step_duration
        angular = float(np.clip(heading_error / max_turn, -1.0, 1.0))
        linear = float(np.clip(distance / max_distance, 0.0, 1.0)) * 2.0 - 1.0
        return np.array([linear, angular], dtype=np.float32)
