"""Geodesic distance fields to an episode's goals (the SPL denominator and the expert's map)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from objnav_env.scene.dataset.episodes import Goal
from objnav_env.scene.navigation.navgrid import NavGrid, geodesic_field


def goal_distance_field(
    grid: NavGrid, goals: Sequence[Goal], cost: np.ndarray | None = None
) -> np.ndarray:
    """(H, W) geodesic distance (metres) over free cells to the nearest view point of any goal
    (a cost-to-go if a per-cell ``cost`` multiplier is given)."""
    points = [np.asarray(g.view_points, dtype=np.float64).reshape(-1, 2) for g in goals]
    cells = grid.world_to_cell(np.concatenate(points)) if points else np.zeros((0, 2), np.int64)
    cells = cells[grid.in_bounds(cells)]
    return geodesic_field(grid.free, cells, grid.cell_size, cost)


def clearance_cost(grid: NavGrid, preferred_clearance: float = 0.25) -> np.ndarray:
    """(H, W) step-cost multiplier of :func:`goal_distance_field`: 1 where the clearance
    (distance to the nearest obstacle) leaves ``preferred_clearance`` metres beyond the robot's
    radius, rising linearly to 5 at the collision limit, so that paths keep to the middle of
    passages."""
    low = grid.config.robot_radius + grid.config.collision_margin
    high = grid.config.robot_radius + preferred_clearance
    return 1.0 + 4.0 * np.clip((high - grid.clearance) / (high - low), 0.0, 1.0)


def downhill_cell(field: np.ndarray, start: tuple[int, int], steps: int) -> tuple[int, int] | None:
    """The cell reached by ``steps`` greedy moves down ``field`` from ``start``.

    Each move goes to the 8-neighbour with the smallest finite value, and stops early at a
    cell no neighbour improves on (a goal). On a geodesic field this walks the shortest path
    towards the nearest goal.

    Args:
        field: (H, W) distance field (``inf`` off the free space), e.g. :func:`goal_distance_field`.
        start: (row, col) to start from.
        steps: most moves.

    Returns:
        (row, col), or ``None`` if ``start`` is outside the grid or no finite cell is next to it.
    """
    height, width = field.shape
    row, col = int(start[0]), int(start[1])
    if not (0 <= row < height and 0 <= col < width):
        return None
    best = float(field[row, col])
    for _ in range(steps):
        window = field[max(row - 1, 0) : row + 2, max(col - 1, 0) : col + 2]
        index = int(np.argmin(window))
        value = float(window.flat[index])
        if not value < best:
            break
        best = value
        row, col = (
            max(row - 1, 0) + index // window.shape[1],
            max(col - 1, 0) + index % window.shape[1],
        )
    return (row, col) if np.isfinite(best) else None
