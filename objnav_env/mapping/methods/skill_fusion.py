"""``skill_fusion``: eroded target detections accumulated with decay (Staroverov et al.).

Each frame's target cells are first eroded on the map (a square kernel of
``2 * erosion_radius + 1`` cells) to drop thin and isolated detections. A per-cell goal
value G then grows by one on the surviving target cells and is multiplied by ``decay``
(α) on every other cell the frame sees. A cell is the target while G > ``threshold``
(T); the found decision fires on any such cell. Cells with evidence below the threshold
(G ≥ :data:`CANDIDATE_VALUE`, about one eroded hit) are the belief's candidates. Labels
only: works with detectors.

``skill_fusion_released`` is the method as the paper's released code runs it
(``sem_objnav/obj_nav/mapper.py``, ``_erode_goal_2d``): each frame's target cells always get
an *opening*, an erosion with a ceil(0.1 m / s) square kernel followed by a dilation with a
ceil(0.2 m / s) one, kept to the frame's target cells; the target cells the opening removes
are left out of the update (their G neither grows nor decays). It takes the tuned ``decay``
and ``threshold`` of ``skill_fusion`` (its ``erosion_radius`` plays no part).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np

from objnav_env.mapping.methods.base import MapState, check_range, register_method, tunable
from objnav_env.mapping.projection import CellObservation

#: Goal value from which sub-threshold evidence counts as a candidate target cell.
CANDIDATE_VALUE = 0.5


@dataclass(frozen=True)
class SkillFusionParams:
    """Attributes:
    erosion_radius: half-size of the square erosion kernel, cells (0: no erosion).
    decay: α, multiplies G on observed non-target cells.
    threshold: T, a cell is the target while G exceeds it.
    """

    erosion_radius: int = tunable(1, 0, 2)
    decay: float = tunable(0.9, 0.5, 0.99)
    threshold: float = tunable(1.5, 0.5, 8.0)

    def __post_init__(self) -> None:
        check_range("skill_fusion", "erosion_radius", self.erosion_radius, 0, 10)
        check_range("skill_fusion", "decay", self.decay, 0.0, 1.0)
        check_range("skill_fusion", "threshold", self.threshold, 0.0, 1000.0)


def erode_cells(index: np.ndarray, shape: tuple[int, int], radius: int) -> np.ndarray:
    """(N,) bool: which of the flat cells ``index`` survive a (2r+1)² erosion of their set.

    Cells outside the set count as background, so a detection narrower than the kernel
    disappears entirely.
    """
    if radius <= 0 or index.size == 0:
        return np.ones(index.size, dtype=bool)
    image, rows, cols = _cell_image(index, shape, radius)
    kernel = np.ones((2 * radius + 1, 2 * radius + 1), dtype=np.uint8)
    eroded = cv2.erode(image, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return eroded[rows, cols].astype(bool)


def _cell_image(
    index: np.ndarray, shape: tuple[int, int], margin: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flat map cells ``index`` (N,) as a uint8 image cropped from a map of ``shape``
    with ``margin`` empty cells on every side, and each cell's (row, col) in it."""
    rows, cols = np.divmod(index, shape[1])
    r0, c0 = rows.min() - margin, cols.min() - margin
    image = np.zeros((rows.max() - r0 + margin + 1, cols.max() - c0 + margin + 1), dtype=np.uint8)
    rows, cols = rows - r0, cols - c0
    image[rows, cols] = 1
    return image, rows, cols


class SkillFusionRule:
    """Per-cell goal value with increment on eroded hits and decay elsewhere."""

    needs_probabilities = False
    has_uncertainty = False

    def __init__(self, params: SkillFusionParams) -> None:
        self.params = params
        self.value = np.zeros(0, dtype=np.float32)

    def reset(self, state: MapState) -> None:
        if self.value.size != state.size:
            self.value = np.zeros(state.size, dtype=np.float32)
        self.value.fill(0.0)

    def evidence(self, state: MapState) -> dict[str, np.ndarray]:
        return {"goal_value": self.value}

    def _erode(self, index: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        return erode_cells(index, shape, self.params.erosion_radius)

    def update(self, cells: CellObservation, state: MapState) -> None:
        assert state.grid is not None
        index, labels = cells.cells, cells.labels
        hit = labels == state.target
        hit[hit] = self._erode(index[hit], state.grid.shape)
        self.value[index[hit]] += 1.0
        self.value[index[~hit]] *= self.params.decay
        value = self.value[index]
        shown = value > self.params.threshold
        state.held_back[index] = ~shown & (value >= CANDIDATE_VALUE)
        labels = labels.copy()
        labels[(labels == state.target) & ~shown] = 0
        labels[shown] = state.target
        state.labels[index] = labels
        state.target_cells[index] = shown
        state.found_cells[index] = shown


def open_cells(index: np.ndarray, shape: tuple[int, int], cell_size: float) -> np.ndarray:
    """(N,) bool: which of the flat cells ``index`` survive the released code's opening of
    their set (erosion with a ceil(0.1 / s)² kernel, then dilation with a ceil(0.2 / s)² one,
    anchored as its ``cv2.erode`` and same-padded ``conv2d`` are)."""
    if index.size == 0:
        return np.ones(0, dtype=bool)
    erode, dilate = math.ceil(0.1 / cell_size - 1e-9), math.ceil(0.2 / cell_size - 1e-9)
    image, rows, cols = _cell_image(index, shape, erode + dilate)
    eroded = cv2.erode(image, np.ones((erode, erode), dtype=np.uint8))
    anchor = (dilate - 1) // 2  # torch's "same" padding puts the extra row and column last
    opened = cv2.dilate(eroded, np.ones((dilate, dilate), dtype=np.uint8), anchor=(anchor, anchor))
    return opened[rows, cols].astype(bool)


@dataclass(frozen=True)
class SkillFusionReleasedParams(SkillFusionParams):
    """The parameters of ``skill_fusion`` (and its tuned values: :attr:`tuned_as`); the
    opening's kernels are fixed, so ``erosion_radius`` is not used."""

    tuned_as: ClassVar[str] = "skill_fusion"


class SkillFusionReleasedRule(SkillFusionRule):
    """Skill fusion with the released code's opening (see the module docstring)."""

    def update(self, cells: CellObservation, state: MapState) -> None:
        assert state.grid is not None
        hit = cells.labels == state.target
        kept = np.ones(cells.cells.size, dtype=bool)
        kept[hit] = open_cells(cells.cells[hit], state.grid.shape, state.grid.cell_size)
        super().update(
            CellObservation(
                cells.cells[kept],
                cells.height[kept],
                cells.distance[kept],
                cells.pixel[kept],
                cells.labels[kept],
            ),
            state,
        )

    def _erode(self, index: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        return np.ones(index.size, dtype=bool)  # the opening in update() replaces the erosion


register_method("skill_fusion", SkillFusionParams, SkillFusionRule)
register_method("skill_fusion_released", SkillFusionReleasedParams, SkillFusionReleasedRule)
