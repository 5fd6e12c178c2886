"""Frontier planning on the agent's own map (Yamauchi 1997): where to drive next.

:class:`FrontierPlanner` sees only what a learned policy sees: the env's own map (explored
and occupied cells from the geometry map, target cells from the method), the robot's
pose and whether its last move collided. It never reads the navigation grid or the
episode's goals. Each step, on a coarse copy of the map:

1. obstacles (mapped ones, and the spots the robot bumped into, which the camera missed)
   are inflated by the robot radius plus a margin; cells around the robot and cells it has
   driven through count as free (the camera cannot see the floor under it);
2. if the method shows the target anywhere, the goal is the set of free cells near it
   (within the found radius less a margin), so the found decision can fire on arrival (a
   target boxed in by furniture falls back to exploring);
   otherwise the goal is the frontier: known-free cells next to unexplored ones;
3. with no frontier left (everything reachable explored, the target still unseen), the goal
   is any free cell farther than 2 m from where it has been, to look from new places;
4. the waypoint is the farthest straight-line-reachable cell down a geodesic field to the
   goal, within the lookahead.

An episode starts with a full turn in place, which fills the map around the start. The
frontier baseline policy (:mod:`objnav_env.agents.frontier_explorer`) drives to the waypoints; the
``ego_maps`` observation can carry them as a hint for learned policies.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import Belief
from objnav_env.scene.navigation.navgrid import geodesic_field
from objnav_env.task.robot import Pose2D, RobotConfig

_OFFSETS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])


def _block_any(mask: np.ndarray, factor: int) -> np.ndarray:
    """(H/f, W/f) bool: any True in each f×f block (edges padded with False)."""
    if factor == 1:
        return mask.copy()
    h, w = mask.shape
    padded = np.zeros((-(-h // factor) * factor, -(-w // factor) * factor), dtype=bool)
    padded[:h, :w] = mask
    return padded.reshape(padded.shape[0] // factor, factor, padded.shape[1] // factor, factor).any(
        axis=(1, 3)
    )


def _disc(radius_cells: int) -> np.ndarray:
    size = 2 * max(radius_cells, 0) + 1
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


def dilate(mask: np.ndarray, radius_cells: int) -> np.ndarray:
    """(H, W) bool: ``mask`` grown by a disc of ``radius_cells`` cells (a copy at radius <= 0)."""
    return cv2.dilate(mask.astype(np.uint8), _disc(radius_cells)).astype(bool)


def look_around_steps(robot: RobotConfig) -> int:
    """Steps of the initial full turn in place at the robot's largest turn per step."""
    turn = np.deg2rad(robot.max_angular_speed_deg * robot.step_duration)
    return int(np.ceil(2 * np.pi / turn))


def grid_cell(grid: MapGrid, x: float, y: float, cell: float, shape: tuple[int, int]) -> np.ndarray:
    """(row, col) of world (x, y) metres on a grid with ``grid``'s origin and ``cell``-metre
    cells of ``shape``, clipped to the grid."""
    origin = grid.origin
    rc = np.array([int((y - origin[1]) // cell), int((x - origin[0]) // cell)])
    return np.clip(rc, 0, np.array(shape) - 1)


@dataclass(frozen=True)
class FrontierConfig:
    """Attributes:
    cell_size: planning cell size, metres (a multiple of the map's).
    obstacle_margin: clearance kept beyond the robot radius, metres.
    lookahead: distance down the field to aim at, metres.
    blind_radius: around the robot this counts as free (the camera cannot see it), metres.
    revisit_distance: with nothing left to explore, go farther than this from the trail, metres.
    """

    cell_size: float = 0.1
    obstacle_margin: float = 0.08
    lookahead: float = 1.0
    blind_radius: float = 0.9
    revisit_distance: float = 2.0


@dataclass(frozen=True)
class PlannerView:
    """What the planner reads each step: the agent's own map and pose, never ground truth.

    Attributes:
        grid: the map grid (world frame).
        occupied: (H, W) bool cells mapped as obstacles.
        explored: (H, W) bool cells seen so far.
        target: (H, W) bool cells the method shows as the target.
        pose: the robot's pose (world frame, metres, radians).
        collided: the last move hit something.
        robot: the robot's settings (radius, turn speed, step duration).
        found_radius: the found rule's radius, metres.
        belief: the method's target belief (accepted / candidate / rejected cells), for
            planners that tell them apart; None when not asked for.
    """

    grid: MapGrid
    occupied: np.ndarray
    explored: np.ndarray
    target: np.ndarray
    pose: Pose2D
    collided: bool
    robot: RobotConfig
    found_radius: float
    belief: Belief | None = None


@dataclass(frozen=True)
class Plan:
    """One step's plan.

    Attributes:
        look_around: still in the initial full turn in place.
        waypoint: world (x, y) metres to drive to, or None (nothing reachable, or at the
            goal: turn in place to look).
        seeking_target: the waypoint leads to a mapped target (not a frontier).
        verifying: the waypoint leads to a candidate target to look at more closely.
        look_at: world (x, y) metres to face when there is no waypoint (a candidate being
            verified), or None (turn in place).
    """

    look_around: bool
    waypoint: np.ndarray | None
    seeking_target: bool = False
    verifying: bool = False
    look_at: np.ndarray | None = None


class FrontierPlanner:
    """Plans waypoints to the nearest frontier, or to the target once it is mapped.

    Call :meth:`step` exactly once per env step (after reset and after every step): it
    records the pose and collisions it needs.
    """

    def __init__(self, config: FrontierConfig = FrontierConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._steps = 0
        self._visited: list[tuple[float, float]] = []
        self._bumps: list[tuple[float, float]] = []

    def step(
        self, view: PlannerView, target: np.ndarray | None = None, avoid: np.ndarray | None = None
    ) -> Plan:
        """Record the pose and last collision, and plan from the current map.

        Args:
            view: the map, pose and collision flag of this step.
            target: (H, W) bool cells to seek instead of ``view.target`` (a planner on top
                chooses which target evidence to drive to).
            avoid: (H, W) bool cells no target goal may lie in (view points already used).
        """
        robot = view.robot
        pose = view.pose
        self._visited.append((pose.x, pose.y))
        if view.collided:  # the last move hit something just ahead: remember it
            reach = robot.radius + 0.08
            self._bumps.append(
                (pose.x + reach * np.cos(pose.yaw), pose.y + reach * np.sin(pose.yaw))
            )
        self._steps += 1
        if self._steps <= look_around_steps(robot):
            return Plan(look_around=True, waypoint=None)
        return self._plan(view, view.target if target is None else target, avoid)

    # ---------------------------------------------------------------- planning
    def _plan(self, view: PlannerView, target_cells: np.ndarray, avoid: np.ndarray | None) -> Plan:
        grid = view.grid
        factor = max(round(self.config.cell_size / grid.cell_size), 1)
        cell = grid.cell_size * factor
        occupied = _block_any(view.occupied, factor)
        # What the robot bumped into is an obstacle the camera missed (too close or too low
        # to map): inflate it like the mapped ones, or the plan keeps grazing it.
        for x, y in self._bumps:
            r, c = grid_cell(grid, x, y, cell, occupied.shape)
            occupied[r, c] = True
        explored = _block_any(view.explored, factor)
        target = _block_any(target_cells, factor)
        avoid_coarse = None if avoid is None else _block_any(avoid, factor)
        here = grid_cell(grid, view.pose.x, view.pose.y, cell, occupied.shape)
        # The camera first sees the floor ~0.7 m ahead: the robot's surroundings and the
        # cells it drove through are known free, though never seen.
        trail = np.zeros_like(occupied)
        for x, y in self._visited[-300:]:
            r, c = grid_cell(grid, x, y, cell, occupied.shape)
            trail[r, c] = True
        around = trail.copy()
        cv2.circle(
            around.view(np.uint8),
            (int(here[1]), int(here[0])),
            int(self.config.blind_radius / cell),
            1,
            -1,
        )
        # Inflate obstacles by the robot radius plus margin; where that closes every way to a
        # goal (a narrow door on the coarse grid), try once more with one cell less.
        inflate = int(np.ceil((view.robot.radius + self.config.obstacle_margin) / cell))
        # A mapped target that cannot be reached (boxed in by furniture) falls back to exploring.
        for seek_target in (True, False) if target.any() else (False,):
            for radius in (inflate, inflate - 1):
                field, traversable = self._field(
                    view.found_radius,
                    occupied,
                    explored,
                    target,
                    around,
                    trail,
                    here,
                    max(radius, 1),
                    cell,
                    seek_target,
                    avoid_coarse,
                )
                if field is not None:
                    return Plan(
                        False, self._waypoint(view, field, traversable, here, cell), seek_target
                    )
        return Plan(False, None)

    def _field(
        self,
        found_radius: float,
        occupied: np.ndarray,
        explored: np.ndarray,
        target: np.ndarray,
        around: np.ndarray,
        trail: np.ndarray,
        here: np.ndarray,
        inflate: int,
        cell: float,
        seek_target: bool,
        avoid: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
        """(cost-to-goal field, traversable cells) on the coarse grid, or (None, None)."""
        blocked = dilate(occupied, inflate)
        free = explored & ~blocked
        free |= around & ~dilate(occupied, max(inflate - 1, 0))
        if seek_target:
            reach = int(np.floor((found_radius - 0.3) / cell))
            near = dilate(target, max(reach, 1))
            traversable = ~blocked | free
            goals = near & traversable
            if avoid is not None:
                goals &= ~avoid
        else:
            unknown = ~(explored | around)
            goals = free & dilate(unknown, 1)
            # A frontier that stays one after we drove by it (unseeable floor) is no goal.
            goals &= ~dilate(trail, 3)
            traversable = free
            if not goals.any():  # all explored, target unseen: look from where we have not been
                goals = free & ~dilate(trail, int(self.config.revisit_distance / cell))
        traversable[here[0], here[1]] = True
        if not goals.any():
            return None, None
        field = geodesic_field(traversable, np.argwhere(goals), cell)
        if not np.isfinite(field[here[0], here[1]]):
            return None, None
        return field, traversable

    def _waypoint(
        self,
        view: PlannerView,
        field: np.ndarray,
        traversable: np.ndarray,
        here: np.ndarray,
        cell: float,
    ) -> np.ndarray | None:
        shape = np.array(field.shape)
        path = [here]
        for _ in range(max(1, int(self.config.lookahead / cell))):
            neighbours = path[-1] + _OFFSETS
            neighbours = neighbours[((neighbours >= 0) & (neighbours < shape)).all(axis=1)]
            values = field[neighbours[:, 0], neighbours[:, 1]]
            best = int(np.argmin(values))
            if not values[best] < field[path[-1][0], path[-1][1]]:
                break
            path.append(neighbours[best])
        origin = np.array(view.grid.origin)
        pose = view.pose
        start = np.array([pose.x, pose.y])
        if len(path) == 1:  # at the goal: look at it
            return None
        for rc in reversed(path[1:]):
            point = origin + (rc[::-1] + 0.5) * cell
            if self._segment_free(view.grid, start, point, traversable, cell):
                return point
        return origin + (path[1][::-1] + 0.5) * cell

    @staticmethod
    def _segment_free(
        grid: MapGrid, start: np.ndarray, end: np.ndarray, traversable: np.ndarray, cell: float
    ) -> bool:
        samples = max(2, int(np.ceil(np.hypot(*(end - start)) / (cell / 4))) + 1)
        points = start + np.linspace(0.0, 1.0, samples)[:, None] * (end - start)
        origin = np.array(grid.origin)
        cells = np.floor((points - origin) / cell).astype(np.int64)[:, ::-1]
        inside = ((cells >= 0) & (cells < np.array(traversable.shape))).all(axis=1)
        return bool(inside.all() and traversable[cells[:, 0], cells[:, 1]].all())
