"""``ground_truth``: the label of the highest point seen per cell.

With ground-truth perception this is the GT semantic map of the explored area (the
first row of the paper's tables); the found decision fires when any mapped target cell
is within the found radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.mapping.methods.base import MapState, register_method
from objnav_env.mapping.projection import CellObservation


@dataclass(frozen=True)
class GroundTruthParams:
    """No parameters."""


class HighestPointRule:
    """Keeps, per cell, the label of the highest point ever seen there."""

    needs_probabilities = False
    has_uncertainty = False

    def __init__(self, params: GroundTruthParams) -> None:
        self.params = params
        self._height = np.zeros(0, dtype=np.float32)

    def reset(self, state: MapState) -> None:
        if self._height.size != state.size:
            self._height = np.zeros(state.size, dtype=np.float32)
        self._height.fill(-np.inf)

    def update(self, cells: CellObservation, state: MapState) -> None:
        higher = cells.height >= self._height[cells.cells] - 1e-3
        index = cells.cells[higher]
        labels = cells.labels[higher]  # type: ignore[index]
        state.labels[index] = labels
        self._height[index] = np.maximum(self._height[index], cells.height[higher])
        is_target = labels == state.target
        state.target_cells[index] = is_target
        state.found_cells[index] = is_target


register_method("ground_truth", GroundTruthParams, HighestPointRule)
