"""Geometry of the map, shared by every method: explored cells, heights, occupancy."""

from __future__ import annotations

import numpy as np

from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.projection import CellObservation


class GeometryMap:
    """Explored cells and the highest point seen per cell.

    Args:
        grid: the map grid.
        obstacle_height: cells whose highest point is above this (metres) are occupied
            (the paper uses 0.1 m).
    """

    def __init__(self, grid: MapGrid, obstacle_height: float = 0.1) -> None:
        self.grid = grid
        self.obstacle_height = obstacle_height
        self._height = np.full(grid.size, -np.inf, dtype=np.float32)

    def reset(self) -> None:
        self._height.fill(-np.inf)

    def update(self, cells: CellObservation) -> None:
        current = self._height[cells.cells]
        self._height[cells.cells] = np.maximum(current, cells.height)

    @property
    def height(self) -> np.ndarray:
        """(H, W) float32 highest point seen per cell, metres; -inf where unexplored."""
        return self._height.reshape(self.grid.shape)

    @property
    def explored(self) -> np.ndarray:
        """(H, W) bool cells seen at least once."""
        return np.isfinite(self.height)

    @property
    def occupied(self) -> np.ndarray:
        """(H, W) bool cells whose highest point is above the obstacle height."""
        return self.height > self.obstacle_height
