"""``latest`` and ``latest_filtered``: each cell shows the most recent prediction.

``latest`` overwrites a cell with the argmax label of the newest frame that sees it.
``latest_filtered`` does the same, but a target prediction whose uncertainty is not below
``max_uncertainty`` (the paper's ρ) is mapped as a plain obstacle (label 0; the geometry
map still marks the cell occupied; those cells are the belief's candidates, a more certain
view may accept them). Both raise the found decision on any target cell.
"""

from __future__ import annotations

from dataclasses import dataclass

from objnav_env.mapping.methods.base import MapState, check_range, register_method, tunable
from objnav_env.mapping.projection import CellObservation


@dataclass(frozen=True)
class LatestParams:
    """No parameters."""


@dataclass(frozen=True)
class LatestFilteredParams:
    """Attributes:
    max_uncertainty: ρ, a target prediction counts only below this normalised entropy.
    """

    max_uncertainty: float = tunable(0.5, 0.05, 0.95)

    def __post_init__(self) -> None:
        check_range("latest_filtered", "max_uncertainty", self.max_uncertainty, 0.0, 1.0)


class LatestRule:
    """Overwrite with the newest label (labels only: works with detectors)."""

    needs_probabilities = False
    has_uncertainty = False

    def __init__(self, params: LatestParams) -> None:
        self.params = params

    def reset(self, state: MapState) -> None:
        del state

    def update(self, cells: CellObservation, state: MapState) -> None:
        labels = cells.labels
        is_target = labels == state.target
        state.labels[cells.cells] = labels
        state.target_cells[cells.cells] = is_target
        state.found_cells[cells.cells] = is_target


class LatestFilteredRule:
    """Overwrite with the newest label, rejecting uncertain target predictions."""

    needs_probabilities = True
    has_uncertainty = True

    def __init__(self, params: LatestFilteredParams) -> None:
        self.params = params

    def reset(self, state: MapState) -> None:
        del state

    def update(self, cells: CellObservation, state: MapState) -> None:
        labels = cells.labels.copy()  # type: ignore[union-attr]
        is_target = labels == state.target
        rejected = is_target & (cells.uncertainty >= self.params.max_uncertainty)
        labels[rejected] = 0
        is_target &= ~rejected
        state.held_back[cells.cells] = rejected
        state.labels[cells.cells] = labels
        state.uncertainty[cells.cells] = cells.uncertainty  # type: ignore[index]
        state.target_cells[cells.cells] = is_target
        state.found_cells[cells.cells] = is_target


register_method("latest", LatestParams, LatestRule)
register_method("latest_filtered", LatestFilteredParams, LatestFilteredRule)
