"""Detection metrics of a map over an episode: #FP and #FN (the paper's definitions).

- **#FP**: target cells ever shown to the agent outside every GT target box, dilated by
  ``dilation`` metres, counted as 8-connected components (one per false detection).
- **#FN**: GT target instances seen (their top-most points entered the map) but never
  shown as the target inside their box.

A GT box is the axis-aligned bounding box of an instance's footprint on the map grid,
grown by ``box_margin`` metres so discretisation at the edges is not counted as false.
"""

from __future__ import annotations

from collections.abc import Mapping

import cv2
import numpy as np

from objnav_env.mapping.grid import MapGrid

#: (row0, row1, col0, col1) map cells, end-exclusive.
Box = tuple[int, int, int, int]


def footprint_box(cells: np.ndarray, source_cell: float, grid: MapGrid, margin: float) -> Box:
    """The map-grid box of footprint ``cells`` (K, 2) (row, col) on a grid with the same
    origin as ``grid`` and ``source_cell`` metres per cell, grown by ``margin`` metres."""
    rows, cols = cells[:, 0], cells[:, 1]
    lo = np.array([rows.min(), cols.min()]) * source_cell - margin
    hi = (np.array([rows.max(), cols.max()]) + 1) * source_cell + margin
    r0, c0 = (int(v) for v in np.floor(lo / grid.cell_size + 1e-9))
    r1, c1 = (int(v) for v in np.ceil(hi / grid.cell_size - 1e-9))
    return (max(r0, 0), min(r1, grid.shape[0]), max(c0, 0), min(c1, grid.shape[1]))


class DetectionCounter:
    """Accumulates what #FP and #FN need over one episode.

    Args:
        dilation: false target cells are dilated by this before counting components, metres.
    """

    def __init__(self, dilation: float = 0.1) -> None:
        self.dilation = dilation
        self.grid: MapGrid | None = None
        self.boxes: dict[int, Box] = {}
        self._shown = np.zeros(0, dtype=bool)
        self._inside = np.zeros(0, dtype=bool)
        self._seen: set[int] = set()

    def reset(self, grid: MapGrid, boxes: Mapping[int, Box]) -> None:
        """Start an episode; ``boxes`` maps each GT target instance id to its map box."""
        self.grid, self.boxes = grid, dict(boxes)
        if self._shown.size != grid.size:
            self._shown = np.zeros(grid.size, dtype=bool)
            self._inside = np.zeros(grid.size, dtype=bool)
        self._shown.fill(False)
        inside = self._inside.reshape(grid.shape)
        inside.fill(False)
        for r0, r1, c0, c1 in self.boxes.values():
            inside[r0:r1, c0:c1] = True
        self._seen = set()
        self._targets = sorted(self.boxes)

    def update(self, cells: np.ndarray, instances: np.ndarray, target_cells: np.ndarray) -> None:
        """One step.

        Args:
            cells: (N,) flat map cells observed this step.
            instances: (N,) GT instance id of each cell's top-most point.
            target_cells: (cells,) bool flat map of cells shown as the target after the update.
        """
        self._shown[cells] |= target_cells[cells]
        for instance in self._targets:  # a few targets per episode: cheaper than set operations
            if instance not in self._seen and (instances == instance).any():
                self._seen.add(int(instance))

    @property
    def inside_goals(self) -> np.ndarray:
        """(cells,) bool flat map of the cells inside a GT target box (the episode's goals)."""
        return self._inside

    def inside_boxes(self, cells: np.ndarray) -> np.ndarray:
        """(N,) bool: which flat map ``cells`` lie inside a GT target box."""
        return self._inside[cells]

    def false_positives(self) -> int:
        """#FP: connected components of dilated false target cells."""
        return len(self.false_detections())

    def false_detections(self) -> np.ndarray:
        """(K, 2) float (row, col) map-cell centroids of the false detections (the #FP components)."""
        assert self.grid is not None, "call reset() first"
        false = (self._shown & ~self._inside).reshape(self.grid.shape)
        if not false.any():
            return np.zeros((0, 2))
        rows, cols = np.nonzero(false)
        k = max(int(round(self.dilation / self.grid.cell_size)), 0)
        r0, c0 = rows.min(), cols.min()
        crop = np.zeros((rows.max() - r0 + 2 * k + 1, cols.max() - c0 + 2 * k + 1), dtype=np.uint8)
        crop[rows - r0 + k, cols - c0 + k] = 1
        if k:
            crop = cv2.dilate(crop, np.ones((2 * k + 1, 2 * k + 1), dtype=np.uint8))
        count, _, _, centroids = cv2.connectedComponentsWithStats(crop, connectivity=8)
        # centroids are (x = col, y = row) in the crop; component 0 is the background.
        return centroids[1:count, ::-1] + np.array([r0 - k, c0 - k])

    def false_negatives(self) -> int:
        """#FN: seen target instances never shown as the target inside their box."""
        assert self.grid is not None, "call reset() first"
        shown = self._shown.reshape(self.grid.shape)
        missed = 0
        for instance in self._seen:
            r0, r1, c0, c1 = self.boxes[instance]
            missed += not shown[r0:r1, c0:c1].any()
        return missed

    def metrics(self) -> dict[str, float]:
        """``{"false_detections": #FP, "missed_detections": #FN}`` for the episode."""
        return {
            "false_detections": float(self.false_positives()),
            "missed_detections": float(self.false_negatives()),
        }
