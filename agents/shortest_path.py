"""The shortest-path expert: drives to the nearest view point of the target category.

It is privileged: it reads the env's navigation grid and the episode's goals. It
plans on the grid's *navigable* cells (clearance with a safety margin), follows the
steepest descent of the geodesic distance with a 0.5 m look-ahead, and at the goal
turns towards the nearest goal instance so that the map can see it (the found
decision itself is the aggregator's).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from agents.base import POLICIES, unwrap
from objnav_env.robot import ContinuousAction, DiscreteAction
from objnav_env.scene.episodes import Goal
from objnav_env.scene.goals import distance_to_footprint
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

    def __init__(self, env: gym.Env, lookahead: float = 1.0, heading_tolerance_deg: float = 15.0) -> None:
        self.env = unwrap(env)
        self.lookahead = lookahead
        self.preferred_clearance = 0.25
        self.approach_margin = 0.3
        self.tolerance = np.deg2rad(heading_tolerance_deg)
        self._field: np.ndarray | None = None
        self._key: tuple[str, str] | None = None

    def reset(self) -> None:
        env = self.env
        key = (env.task.episode.scene, env.task.episode.target)
        if key != self._key:
            grid = env.assets.grid
            goals = tuple(self._approach_points(goal) for goal in env.task.goals)
            self._field = goal_distance_field(grid, goals, cost=self._clearance_cost(grid))
            self._key = key

    def _approach_points(self, goal: Goal) -> Goal:
        """The goal with only the view points well inside the found radius (all of them if
        none is): stopping at the edge of the success distance would leave the mapped
        target just outside the aggregator's found radius."""
        env = self.env
        grid = env.assets.grid
        footprint = env.assets.footprints[goal.instance_id]
        limit = env.config.task.found_radius - self.approach_margin
        points = np.asarray(goal.view_points).reshape(-1, 2)
        close = [p for p in points if distance_to_footprint(grid, footprint, p) <= limit]
        return replace(goal, view_points=tuple(map(tuple, close))) if close else goal

    def _clearance_cost(self, grid) -> np.ndarray:
        """Step cost multiplier: 1 in open space, up to 5 next to obstacles, so that
        paths keep to the middle of passages."""
        low = grid.config.robot_radius + grid.config.collision_margin
        high = grid.config.robot_radius + self.preferred_clearance
        return 1.0 + 4.0 * np.clip((high - grid.clearance) / (high - low), 0.0, 1.0)

    def _waypoint(self, xy: np.ndarray) -> np.ndarray | None:
        """The farthest point down the geodesic field from ``xy`` that a straight drive
        reaches through safe cells; None when already at a goal."""
        grid = self.env.assets.grid
        rc = grid.world_to_cell(xy)
        field, safe = self._field, grid.free
        if not grid.in_bounds(rc) or not np.isfinite(field[rc[0], rc[1]]):
            return None
        path = [rc]
        for _ in range(max(1, int(self.lookahead / grid.cell_size))):
            neighbours = path[-1] + _OFFSETS
            neighbours = neighbours[grid.in_bounds(neighbours)]
            values = field[neighbours[:, 0], neighbours[:, 1]]
            best = int(np.argmin(values))
            if not values[best] < field[path[-1][0], path[-1][1]]:
                break
            path.append(neighbours[best])
        if len(path) == 1:
            return None
        for cell in reversed(path[1:]):
            target = grid.cell_to_world(cell)
            if self._segment_clear(xy, target, safe):
                return target
        # No straight drive along the path is safe from here (we are off-centre next to an
        # obstacle): recentre in the current cell first, from where the next cell is.
        centre = grid.cell_to_world(rc)
        return centre if np.hypot(*(centre - xy)) > 0.01 else grid.cell_to_world(path[1])

    def _segment_clear(self, start: np.ndarray, end: np.ndarray, safe: np.ndarray) -> bool:
        grid = self.env.assets.grid
        samples = max(2, int(np.ceil(np.hypot(*(end - start)) / (grid.cell_size / 8))) + 1)
        points = start + np.linspace(0.0, 1.0, samples)[:, None] * (end - start)
        cells = grid.world_to_cell(points)
        return bool(grid.in_bounds(cells).all() and safe[cells[:, 0], cells[:, 1]].all())

    def _face_goal(self, x: float, y: float) -> np.ndarray:
        goals = self.env.task.goals
        centres = np.array([g.position[:2] for g in goals])
        nearest = centres[np.argmin(np.hypot(*(centres - (x, y)).T))]
        return nearest

    def act(self, observation: dict[str, Any]) -> Any:
        del observation  # privileged: reads the env instead
        if self._field is None:
            self.reset()
        pose = self.env.pose
        xy = np.array([pose.x, pose.y])
        waypoint = self._waypoint(xy)
        if waypoint is None:  # at a view point: face the goal, then look around
            aim = self._face_goal(pose.x, pose.y)
            error = _wrap(float(np.arctan2(aim[1] - pose.y, aim[0] - pose.x)) - pose.yaw)
            if abs(error) < np.deg2rad(10):
                error = np.deg2rad(30)
            return self._command(error, 0.0)
        error = _wrap(float(np.arctan2(waypoint[1] - pose.y, waypoint[0] - pose.x)) - pose.yaw)
        distance = float(np.hypot(*(waypoint - xy)))
        return self._command(error, distance if abs(error) < self.tolerance else 0.0)

    def _command(self, heading_error: float, distance: float) -> Any:
        """Turn in place by the heading error, or drive ``distance`` metres along an arc
        whose chord points at the waypoint (an arc turning by 2e has its chord at e)."""
        config = self.env.config.robot
        actions = self.env.actions
        if isinstance(actions, DiscreteAction):
            if distance > 0 and abs(heading_error) < np.deg2rad(config.turn_angle_deg) / 2:
                return DiscreteAction.FORWARD
            return DiscreteAction.TURN_LEFT if heading_error > 0 else DiscreteAction.TURN_RIGHT
        assert isinstance(actions, ContinuousAction)
        max_turn = np.deg2rad(config.max_angular_speed_deg) * config.step_duration
        max_distance = config.max_linear_speed * config.step_duration
        rotation = 2.0 * heading_error if distance > 0 else heading_error
        angular = float(np.clip(rotation / max_turn, -1.0, 1.0))
        linear = float(np.clip(distance / max_distance, 0.0, 1.0)) * 2.0 - 1.0
        return np.array([linear, angular], dtype=np.float32)
