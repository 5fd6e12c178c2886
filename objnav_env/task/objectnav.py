"""The ObjectNav task: goal distances, success, reward terms."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from objnav_env.core.validation import check_choice, check_flag, check_int, check_number
from objnav_env.scene.dataset.episodes import Episode, Goal
from objnav_env.scene.dataset.fields import clearance_cost, downhill_cell, goal_distance_field
from objnav_env.scene.navigation.goals import (
    FirstHit,
    distance_to_footprint,
    visible_from,
)
from objnav_env.scene.navigation.navgrid import NavGrid

#: How the found radius around the agent becomes map cells: ``"centres"`` (ours: the cells whose
#: centre lies within it) or ``"released"`` (the paper's released mapper: the disk ``cv2.circle``
#: fills around the agent's cell, with the radius truncated to whole cells).
FOUND_DISKS = ("centres", "released")


@dataclass(frozen=True)
class TaskConfig:
    """ObjectNav rules and reward weights.

    Attributes:
        success_distance: a found decision succeeds within this horizontal distance of a
            target instance's footprint, metres (Habitat: 1.0), if the instance is visible.
        found_radius: the methods' found rule looks for mapped target cells within
            this distance of the agent, metres. The paper defines 1.0; its released code
            uses 0.9 to absorb the map's discretisation (a cell centre may lie half a cell
            diagonal beyond the object point it maps), and so do we by default.
        found_disk: how the found radius becomes map cells:
            ``"centres"`` (cells whose centre lies within it) or ``"released"`` (the disk
            ``cv2.circle`` fills around the agent's cell with the radius in whole cells, as the
            released mapper tests it); see :data:`FOUND_DISKS`.
        max_steps: episode step limit (truncation).
        end_on_found: the found decision ends the episode (``terminated``). False keeps the
            episode running to the step limit with the first decision scored, which is how
            shared-trajectory evaluation drives many methods along one trajectory.
        reward_progress: reward per metre of decrease of the geodesic distance to the goal.
        reward_collision: reward per step with a collision.
        reward_success: reward for a correct found decision.
        reward_step: reward per step (a time penalty).
        reward_false_found: reward for a false found decision (0: none, the released
            shaping; the episode's end costs it the success it could still reach). A negative
            value charges a look-alike accepted for the target.
    """

    success_distance: float = 1.0
    found_radius: float = 0.9
    found_disk: str = "centres"
    max_steps: int = 1000
    end_on_found: bool = True
    reward_progress: float = 1.0
    reward_collision: float = -0.1
    reward_success: float = 10.0
    reward_step: float = -0.0025
    reward_false_found: float = 0.0

    def __post_init__(self) -> None:
        for name in ("success_distance", "found_radius"):
            check_number(f"TaskConfig.{name}", getattr(self, name), 0.01, 5.0, "m")
        check_choice("TaskConfig.found_disk", self.found_disk, FOUND_DISKS)
        check_int("TaskConfig.max_steps", self.max_steps, 1)
        check_number("TaskConfig.reward_false_found", self.reward_false_found, -100.0, 0.0)
        check_flag("TaskConfig.end_on_found", self.end_on_found)


class ObjectNavTask:
    """One episode's goal geometry and rules.

    Args:
        config: rules and rewards.
        episode: the episode.
        goals: its goal instances (with view points).
        grid: the scene's navigation grid.
        footprints: instance id → (K, 2) footprint cells on ``grid``.
        visibility_targets: instance id → (P, 3) sample points for line-of-sight tests.
        first_hit: the simulator's ray test.
        eye_height: camera height, metres.
        distance_field: (H, W) geodesic distance to the nearest view point, metres;
            computed from the goals when not given (pass a cached one to save time).
    """

    def __init__(
        self,
        config: TaskConfig,
        episode: Episode,
        goals: tuple[Goal, ...],
        grid: NavGrid,
        footprints: Mapping[int, np.ndarray],
        visibility_targets: Mapping[int, np.ndarray],
        first_hit: FirstHit,
        eye_height: float,
        distance_field: np.ndarray | None = None,
    ) -> None:
        self.config = config
        self.episode = episode
        self.goals = goals
        self.grid = grid
        self._footprints = footprints
        self._targets = visibility_targets
        self._first_hit = first_hit
        self._eye_height = eye_height
        self.distance_field = (
            goal_distance_field(grid, goals) if distance_field is None else distance_field
        )
        self._last_success: tuple[tuple[float, float], bool] | None = None

    def distance_to_goal(self, xy: tuple[float, float]) -> float:
        """Geodesic distance (metres) from world ``xy`` to the nearest view point.

        Positions off the free grid take the best value of their 3×3 neighbourhood.
        """
        rc = self.grid.world_to_cell(np.asarray(xy))
        rows = slice(max(rc[0] - 1, 0), rc[0] + 2)
        cols = slice(max(rc[1] - 1, 0), rc[1] + 2)
        if self.grid.in_bounds(rc) and np.isfinite(self.distance_field[rc[0], rc[1]]):
            return float(self.distance_field[rc[0], rc[1]])
        window = self.distance_field[rows, cols]
        return float(window.min()) if window.size else float("inf")

    @cached_property
    def guidance_field(self) -> np.ndarray:
        """(H, W) clearance-weighted cost-to-go to the nearest view point
        (:func:`~objnav_env.scene.dataset.fields.clearance_cost`): its paths keep to the middle
        of passages, as a robot can drive them; built on first use."""
        return goal_distance_field(self.grid, self.goals, cost=clearance_cost(self.grid))

    def bearing_to_goal(self, xy: tuple[float, float], lookahead: float = 0.5) -> float | None:
        """World direction (radians, counter-clockwise from +x) in which the path to the nearest
        view point leaves world ``xy``: towards the point ``lookahead`` metres down
        :attr:`guidance_field`. ``None`` at a view point or where no path leads on.
        """
        start = self.grid.world_to_cell(np.asarray(xy))
        steps = max(int(round(lookahead / self.grid.cell_size)), 1)
        end = downhill_cell(self.guidance_field, (int(start[0]), int(start[1])), steps)
        if end is None or end == (int(start[0]), int(start[1])):
            return None
        x, y = self.grid.cell_to_world(np.asarray(end))
        return float(np.arctan2(y - xy[1], x - xy[0]))

    def is_success(self, xy: tuple[float, float]) -> bool:
        """Whether a found decision at world ``xy`` is correct: within the success distance
        of a goal instance that is visible from the camera there.

        The last answer is kept: a shared rollout asks once per method at the same position
        (the scene is static, so the answer for a position never changes).
        """
        key = (float(xy[0]), float(xy[1]))
        if self._last_success is not None and self._last_success[0] == key:
            return self._last_success[1]
        eye = np.array([[xy[0], xy[1], self._eye_height]])
        success = False
        for goal in self.goals:
            footprint = self._footprints[goal.instance_id]
            if distance_to_footprint(self.grid, footprint, xy) > self.config.success_distance:
                continue
            if visible_from(
                self._first_hit, eye, self._targets[goal.instance_id], goal.instance_id
            )[0]:
                success = True
                break
        self._last_success = (key, success)
        return success

    def reward(
        self,
        previous_distance: float,
        distance: float,
        collided: bool,
        success: bool,
        found: bool = False,
    ) -> dict[str, float]:
        """The reward terms of one step (sum them for the reward); ``found``: a found decision
        was made this step (false if not ``success``)."""
        progress = (
            previous_distance - distance
            if np.isfinite(previous_distance) and np.isfinite(distance)
            else 0.0
        )
        return {
            "progress": self.config.reward_progress * float(progress),
            "collision": self.config.reward_collision * float(collided),
            "success": self.config.reward_success * float(success),
            "step": self.config.reward_step,
            "false_found": self.config.reward_false_found * float(found and not success),
        }
