"""``hits_views``: probabilistic counting of target hits per close view (Thrun et al.).

Every cell seen from closer than ``view_distance`` counts a view, and a hit if it is
predicted as the target. Once a target cell has ``min_views`` close views its hit ratio
decides: at least ``min_ratio`` makes it a found-capable target; below, it is classified
as a false detection and the target is no longer mapped there (blacklisted for the rest
of the episode; the belief's *rejected* cells). Labels only: works with detectors.

``hits_views_released`` is the method as the paper's released code runs it
(``sem_objnav/obj_nav/mapper.py``, the ``_hv`` aggregation): every observed cell counts a
view, near or far, and only hits need the view distance; a cell shows the target once it has
a hit, whatever its newest label; the comparisons are strict (``views > v``, ``hits / views
> θ``); and a cell is judged only when the robot stands within the found radius of it, at
the found check, where a ratio at or below θ blacklists it. It takes the tuned parameters
of ``hits_views`` (the same values, other semantics).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from objnav_env.mapping.methods.base import MapState, check_range, register_method, tunable
from objnav_env.mapping.projection import CellObservation


@dataclass(frozen=True)
class HitsViewsParams:
    """Attributes:
    view_distance: d_view, a cell seen from closer than this counts a view, metres.
    min_views: v, close views needed before a target cell is judged.
    min_ratio: θ, the hits / views ratio a real target cell reaches.
    """

    view_distance: float = tunable(2.5, 1.0, 4.0)
    min_views: int = tunable(3, 1, 15)
    min_ratio: float = tunable(0.5, 0.1, 0.9)

    def __post_init__(self) -> None:
        check_range("hits_views", "view_distance", self.view_distance, 0.1, 10.0)
        check_range("hits_views", "min_views", self.min_views, 1, 1000)
        check_range("hits_views", "min_ratio", self.min_ratio, 0.0, 1.0)


class HitsViewsRule:
    """Counts hits and views per cell; blacklists cells whose ratio stays low."""

    needs_probabilities = False
    has_uncertainty = False

    def __init__(self, params: HitsViewsParams) -> None:
        self.params = params
        self.hits = np.zeros(0, dtype=np.int32)
        self.views = np.zeros(0, dtype=np.int32)
        self.blacklisted = np.zeros(0, dtype=bool)

    def reset(self, state: MapState) -> None:
        if self.hits.size != state.size:
            self.hits = np.zeros(state.size, dtype=np.int32)
            self.views = np.zeros(state.size, dtype=np.int32)
            self.blacklisted = np.zeros(state.size, dtype=bool)
        self.hits.fill(0)
        self.views.fill(0)
        self.blacklisted.fill(False)

    def evidence(self, state: MapState) -> dict[str, np.ndarray]:
        return {"hits": self.hits, "views": self.views}

    def update(self, cells: CellObservation, state: MapState) -> None:
        index, labels = cells.cells, cells.labels
        is_target = labels == state.target
        close = cells.distance < self.params.view_distance
        self.views[index[close]] += 1
        self.hits[index[close & is_target]] += 1
        hits, views = self.hits[index], self.views[index]
        judged = views >= self.params.min_views
        real = judged & (hits >= self.params.min_ratio * views)
        self.blacklisted[index[judged & ~real & (hits > 0)]] = True
        shown = is_target & ~self.blacklisted[index]
        labels = np.where(is_target & ~shown, 0, labels).astype(np.uint8)
        state.labels[index] = labels
        state.target_cells[index] = shown
        state.found_cells[index] = shown & real
        state.rejected_cells[index] = self.blacklisted[index]


@dataclass(frozen=True)
class HitsViewsReleasedParams(HitsViewsParams):
    """The parameters of ``hits_views`` (and its tuned values: :attr:`tuned_as`)."""

    tuned_as: ClassVar[str] = "hits_views"


class HitsViewsReleasedRule(HitsViewsRule):
    """Hits / views with the released code's semantics (see the module docstring)."""

    def update(self, cells: CellObservation, state: MapState) -> None:
        index, labels = cells.cells, cells.labels
        is_target = labels == state.target
        close = cells.distance < self.params.view_distance
        self.views[index] += 1
        self.hits[index[close & is_target]] += 1
        hits, views = self.hits[index], self.views[index]
        shown = (hits > 0) & ~self.blacklisted[index]
        real = (views > self.params.min_views) & (hits > self.params.min_ratio * views)
        labels = np.where(is_target & ~shown, 0, labels)
        state.labels[index] = np.where(shown, state.target, labels).astype(np.uint8)
        state.target_cells[index] = shown
        state.found_cells[index] = shown & real

    def judge_near(self, near: np.ndarray, state: MapState) -> None:
        """The found check with the robot within the found radius of the flat map cells
        ``near`` (target cells only): those judged (``views > v``) with a ratio at or below
        θ are blacklisted for the episode."""
        hits, views = self.hits[near], self.views[near]
        judged = views > self.params.min_views
        rejected = near[judged & (hits > 0) & ~(hits > self.params.min_ratio * views)]
        if rejected.size:
            self.blacklisted[rejected] = True
            state.target_cells[rejected] = False
            state.found_cells[rejected] = False
            state.rejected_cells[rejected] = True
            state.labels[rejected] = 0


register_method("hits_views", HitsViewsParams, HitsViewsRule)
register_method("hits_views_released", HitsViewsReleasedParams, HitsViewsReleasedRule)
