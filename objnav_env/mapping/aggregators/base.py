"""The aggregator interface: per-frame cell observations in, a semantic map and a found decision out."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.projection import CellObservation
from objnav_env.registry import Registry


class Aggregator(Protocol):
    """Temporal aggregation of perception into a top-down semantic map.

    Every method consumes the same :class:`CellObservation` per step, which is what lets
    one trajectory drive many aggregators at once.

    Attributes:
        needs_probabilities: whether it needs per-pixel class probabilities
            (label-only perception such as detectors is refused).
    """

    needs_probabilities: bool

    def reset(self, grid: MapGrid, target: int) -> None:
        """Start a new map for target category index ``target``."""

    def update(self, cells: CellObservation) -> None:
        """Fuse one frame's cells."""

    def labels(self) -> np.ndarray:
        """(H, W) int category map (0 = unknown)."""

    def uncertainty(self) -> np.ndarray | None:
        """(H, W) float32 uncertainty in [0, 1], or None if the method has none."""

    def target_mask(self) -> np.ndarray:
        """(H, W) bool cells currently mapped as the target."""

    def found(self, agent_xy: tuple[float, float], radius: float) -> bool:
        """The found decision: is the agent at world ``agent_xy`` (m) within ``radius`` m of the target?"""


AGGREGATORS: Registry[Aggregator] = Registry("aggregator")
