"""Geodesic distance fields to an episode's goals (the SPL denominator and the expert's map)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from objnav_env.scene.dataset.episodes import Goal
from objnav_env.scene.navigation.navgrid import NavGrid, geodesic_field


def goal_distance_field(grid: NavGrid, goals: Sequence[Goal], cost: np.ndarray | None = None) -> np.ndarray:
    """(H, W) geodesic distance (metres) over free cells to the nearest view point of any goal
    (a cost-to-go if a per-cell ``cost`` multiplier is given)."""
    points = [np.asarray(g.view_points, dtype=np.float64).reshape(-1, 2) for g in goals]
    cells = grid.world_to_cell(np.concatenate(points)) if points else np.zeros((0, 2), np.int64)
    cells = cells[grid.in_bounds(cells)]
    return geodesic_field(grid.free, cells, grid.cell_size, cost)
