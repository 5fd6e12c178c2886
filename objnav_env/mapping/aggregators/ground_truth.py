"""``ground_truth``: the GT label of the top-most point seen per cell."""

from __future__ import annotations

import numpy as np

from objnav_env.mapping.aggregators.base import AGGREGATORS
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.projection import CellObservation


@AGGREGATORS.register("ground_truth")
class GroundTruthAggregator:
    """Keeps, per cell, the label of the highest point ever seen there.

    With ground-truth perception this is the GT semantic map of the explored area;
    the found decision fires when any mapped target cell is within the found radius.
    """

    needs_probabilities = False

    def __init__(self) -> None:
        self.grid: MapGrid | None = None
        self.target = -1
        self._labels = np.zeros(0, dtype=np.uint8)
        self._height = np.zeros(0, dtype=np.float32)

    def reset(self, grid: MapGrid, target: int) -> None:
        self.grid = grid
        self.target = target
        if self._labels.size != grid.size:
            self._labels = np.zeros(grid.size, dtype=np.uint8)
            self._height = np.zeros(grid.size, dtype=np.float32)
        self._labels.fill(0)
        self._height.fill(-np.inf)

    def update(self, cells: CellObservation) -> None:
        assert cells.labels is not None, "ground_truth aggregation needs gathered labels"
        higher = cells.height >= self._height[cells.cells] - 1e-3
        index = cells.cells[higher]
        self._labels[index] = cells.labels[higher]
        self._height[index] = np.maximum(self._height[index], cells.height[higher])

    def labels(self) -> np.ndarray:
        assert self.grid is not None, "call reset() first"
        return self._labels.reshape(self.grid.shape)

    def uncertainty(self) -> None:
        return None

    def target_mask(self) -> np.ndarray:
        return self.labels() == self.target

    def found(self, agent_xy: tuple[float, float], radius: float) -> bool:
        assert self.grid is not None, "call reset() first"
        return self.grid.any_within(self.target_mask(), agent_xy, radius)
