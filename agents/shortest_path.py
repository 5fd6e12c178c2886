"""The shortest-path expert: drives to the nearest view point of the target category.

It is privileged: it reads the env's navigation grid and the episode's goals. It plans
a clearance-weighted geodesic field over the free cells (paths keep to the middle of
passages), aims at the farthest point down that field a straight drive reaches, checks
each command by simulating its motion on the grid before sending it, and at the goal
turns towards the nearest goal instance so that the map can see it. The found decision
itself is the method's.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from objnav_env.agents import control
from objnav_env.agents.base import POLICIES, Policy, unwrap
from objnav_env.scene.dataset.episodes import Goal
from objnav_env.scene.dataset.fields import clearance_cost, goal_distance_field
from objnav_env.scene.navigation.goals import distance_to_footprint
from objnav_env.task.robot import (
    DiscreteAction,
    Motion,
    Pose2D,
    integrate,
    motion_type,
)

#: At its view point the expert faces the goal to within this angle before looking around, radians.
_FACING = np.deg2rad(10)
_OFFSETS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


@POLICIES.register("shortest_path")
class ShortestPathExpert(Policy):
    """Privileged geodesic path follower.

    Args:
        env: the env it acts in (wrappers allowed).
        lookahead: distance along the path to aim at, metres.
        heading_tolerance_deg: drive forward only when the waypoint is within this angle.

    Attributes:
        perception_independent: True: its trajectory ignores perception, so one rollout
            can score every method (shared-trajectory evaluation).
        protocol: the scoring protocol evaluation applies by default (``"arrival"``).
    """

    perception_independent = True
    #: How evaluation scores it by default: the released protocol, which ends the episode
    #: when the expert has arrived at its view point (see :meth:`arrived`).
    protocol = "arrival"
    knows_arrival = True

    def __init__(
        self, env: gym.Env, lookahead: float = 1.0, heading_tolerance_deg: float = 15.0
    ) -> None:
        self.env = unwrap(env)
        self.lookahead = lookahead
        self.preferred_clearance = 0.25
        self.approach_margin = 0.3
        self.safety_margin = 0.03
        self.tolerance = np.deg2rad(heading_tolerance_deg)
        self._field: np.ndarray | None = None
        self._key: tuple[str, str] | None = None

    def reset(self) -> None:
        env = self.env
        key = (env.task.episode.scene, env.task.episode.target)
        if key != self._key:
            grid = env.assets.grid
            goals = tuple(self._approach_points(goal) for goal in env.task.goals)
            self._field = goal_distance_field(
                grid, goals, cost=clearance_cost(grid, self.preferred_clearance)
            )
            safe = (
                grid.clearance
                >= grid.config.robot_radius + grid.config.collision_margin + self.safety_margin
            )
            self._mask_ladder = (safe, grid.free)
            self._key = key

    def _approach_points(self, goal: Goal) -> Goal:
        """The goal with only the view points well inside the found radius (all of them if
        none is): stopping at the edge of the success distance would leave the mapped
        target just outside the method's found radius."""
        env = self.env
        grid = env.assets.grid
        footprint = env.assets.footprints[goal.instance_id]
        limit = env.config.task.found_radius - self.approach_margin
        points = np.asarray(goal.view_points).reshape(-1, 2)
        close = [p for p in points if distance_to_footprint(grid, footprint, p) <= limit]
        return replace(goal, view_points=tuple(map(tuple, close))) if close else goal

    def _masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(safe, free): cells with a small margin beyond collision-free, and all
        collision-free cells (built once per scene in :meth:`reset`). Moves prefer the
        first and fall back to the second."""
        return self._mask_ladder

    def _waypoint(self, xy: np.ndarray) -> np.ndarray | None:
        """The farthest point down the geodesic field from ``xy`` that a straight drive
        reaches through safe (else free) cells; None when already at a goal."""
        grid = self.env.assets.grid
        rc = grid.world_to_cell(xy)
        field = self._field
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
        for mask in self._masks():
            for cell in reversed(path[1:]):
                target = grid.cell_to_world(cell)
                if self._segment_clear(xy, target, mask):
                    return target
        # No straight drive along the path is possible from here (we are off-centre next to
        # an obstacle): recentre in the current cell first, from where the next cell is.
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
        return centres[np.argmin(np.hypot(*(centres - (x, y)).T))]

    def arrived(self) -> bool:
        """Whether the expert has arrived: it stands at its view point (the bottom of its
        field) facing the nearest goal instance, the state from which it would start looking
        around. The released protocol ends the episode here."""
        if self._field is None:
            self.reset()
        pose = self.env.pose
        if self._waypoint(np.array([pose.x, pose.y])) is not None:
            return False
        return abs(self._heading_error(self._face_goal(pose.x, pose.y))) < _FACING

    def act(self, observation: dict[str, Any]) -> Any:
        del observation  # privileged: reads the env instead
        if self._field is None:
            self.reset()
        pose = self.env.pose
        xy = np.array([pose.x, pose.y])
        waypoint = self._waypoint(xy)
        if waypoint is None:  # at a view point: face the goal, then look around
            error = self._heading_error(self._face_goal(pose.x, pose.y))
            return self._command(error if abs(error) >= _FACING else np.deg2rad(30), 0.0)
        if isinstance(motion_type(self.env.actions), DiscreteAction):
            return self._discrete_step(xy)
        error = self._heading_error(waypoint)
        if abs(error) >= self.tolerance:
            return self._command(error, 0.0)
        # Drive, shortening the move if the predicted arc would leave the safe cells.
        distance = float(np.hypot(*(waypoint - xy)))
        for mask in self._masks():
            for fraction in (1.0, 0.5, 0.25):
                command = self._command(error, distance * fraction)
                if not self._would_collide(command, mask):
                    return command
        return self._command(error if abs(error) > np.deg2rad(1) else np.deg2rad(30), 0.0)

    def _discrete_step(self, xy: np.ndarray) -> int:
        """Discrete headings cannot follow a path exactly: try a forward move after each
        number of turns, pick the heading whose move ends lowest on the field, and turn
        towards it (or go forward if it is the current one)."""
        config = self.env.config.robot
        grid = self.env.assets.grid
        turn = np.deg2rad(config.turn_angle_deg)
        turns = int(round(2 * np.pi / turn))
        pose = self.env.pose
        best, best_value = None, self._field[tuple(grid.world_to_cell(xy))]
        headings = sorted(range(-(turns // 2) + 1, turns // 2 + 1), key=abs)
        for penalty, mask in zip((0.0, 0.2), self._masks()):
            for k in headings:
                heading = pose.yaw + k * turn
                end = xy + config.forward_step * np.array([np.cos(heading), np.sin(heading)])
                if not self._segment_clear(xy, end, mask):
                    continue
                value = self._field[tuple(grid.world_to_cell(end))] + 0.05 * abs(k) + penalty
                if value < best_value - 1e-6:
                    best, best_value = k, value
        if best is None:
            # No full step fits (a passage the 30-degree headings cannot line up with): accept
            # a step the env will cut short just before the obstacle, if it still makes progress.
            for k in headings:
                end, _, travelled = integrate(
                    Pose2D(pose.x, pose.y, pose.yaw + k * turn),
                    Motion(config.forward_step, 0.0),
                    grid.is_free_xy,
                )
                value = (
                    self._field[tuple(grid.world_to_cell(np.array([end.x, end.y])))]
                    + 0.05 * abs(k)
                    + 0.3
                )
                if travelled > 0.02 and value < best_value - 1e-6:
                    best, best_value = k, value
        if best is None:  # nothing makes progress: look around
            return DiscreteAction.TURN_LEFT
        if best == 0:
            return DiscreteAction.FORWARD
        return DiscreteAction.TURN_LEFT if best > 0 else DiscreteAction.TURN_RIGHT

    def _heading_error(self, point: np.ndarray) -> float:
        return control.heading_error(self.env.pose, point)

    def _would_collide(self, command: Any, safe: np.ndarray) -> bool:
        """Whether the command's motion, simulated on the grid, leaves the ``safe`` cells."""
        grid = self.env.assets.grid

        def is_safe(x: float, y: float) -> bool:
            cell = grid.world_to_cell(np.array([x, y]))
            return bool(grid.in_bounds(cell) and safe[cell[0], cell[1]])

        return integrate(self.env.pose, self.env.actions.motion(command), is_safe)[1]

    def _command(self, error: float, distance: float) -> Any:
        return control.command(self.env.actions, self.env.config.robot, error, distance)
