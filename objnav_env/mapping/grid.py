"""The top-down map grid shared by projection, aggregation and ego maps."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from objnav_env.task.objectnav import FOUND_DISKS


@dataclass(frozen=True)
class MapGrid:
    """A world-aligned grid: cell (row, col) covers
    ``x in [x0 + col*s, x0 + (col+1)*s)``, ``y in [y0 + row*s, y0 + (row+1)*s)``.

    Attributes:
        origin: world (x, y) of the corner of cell (0, 0), metres.
        cell_size: metres per cell.
        shape: (rows, cols).
        disk: how :meth:`cells_within` turns a radius into cells (:data:`FOUND_DISKS`).
    """

    origin: tuple[float, float]
    cell_size: float
    shape: tuple[int, int]
    disk: str = "centres"

    def __post_init__(self) -> None:
        if self.disk not in FOUND_DISKS:
            raise ValueError(f"unknown found disk {self.disk!r}; known: {', '.join(FOUND_DISKS)}")

    @classmethod
    def covering(
        cls,
        lo: tuple[float, float],
        hi: tuple[float, float],
        cell_size: float,
        disk: str = "centres",
    ) -> MapGrid:
        """The grid of ``cell_size`` cells covering the world box ``lo``..``hi`` (metres)."""
        if not (np.isfinite(cell_size) and 0.005 <= cell_size <= 1.0):
            raise ValueError(f"map cell size must be in [0.005, 1.0] m, got {cell_size}")
        cols = int(np.ceil((hi[0] - lo[0]) / cell_size))
        rows = int(np.ceil((hi[1] - lo[1]) / cell_size))
        return cls((float(lo[0]), float(lo[1])), float(cell_size), (rows, cols), disk)

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """World x (cols,) and y (rows,) of the cell centres, metres."""
        xs = self.origin[0] + (np.arange(self.shape[1]) + 0.5) * self.cell_size
        ys = self.origin[1] + (np.arange(self.shape[0]) + 0.5) * self.cell_size
        return xs, ys

    def window(self, xy: tuple[float, float], radius: float) -> tuple[slice, slice]:
        """Row and column slices of the cells within ``radius`` metres (box) of world ``xy``."""
        col0 = int(np.floor((xy[0] - radius - self.origin[0]) / self.cell_size))
        row0 = int(np.floor((xy[1] - radius - self.origin[1]) / self.cell_size))
        col1 = int(np.floor((xy[0] + radius - self.origin[0]) / self.cell_size)) + 1
        row1 = int(np.floor((xy[1] + radius - self.origin[1]) / self.cell_size)) + 1
        return (
            slice(max(row0, 0), min(max(row1, 0), self.shape[0])),
            slice(max(col0, 0), min(max(col1, 0), self.shape[1])),
        )

    def cells_within(self, mask: np.ndarray, xy: tuple[float, float], radius: float) -> np.ndarray:
        """(K,) int64 flat indices of the True cells of ``mask`` (H, W) within ``radius`` metres
        of world ``xy``: whose centres lie within it, or with ``disk="released"`` those of the
        released mapper's disk (:meth:`released_disk`)."""
        if self.disk == "released":
            rows, cols = self.released_disk(xy, radius)
            inside = mask[rows, cols]
            return (rows[inside] * self.shape[1] + cols[inside]).astype(np.int64)
        rows, cols = self.window(xy, radius)
        sub = mask[rows, cols]
        if not sub.any():
            return np.zeros(0, dtype=np.int64)
        r, c = np.nonzero(sub)
        r, c = r + rows.start, c + cols.start
        x = self.origin[0] + (c + 0.5) * self.cell_size
        y = self.origin[1] + (r + 0.5) * self.cell_size
        near = (x - xy[0]) ** 2 + (y - xy[1]) ** 2 <= radius**2
        return (r[near] * self.shape[1] + c[near]).astype(np.int64)

    def released_disk(
        self, xy: tuple[float, float], radius: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the cells the released mapper tests around world ``xy``: the disk
        ``cv2.circle`` fills at the agent's cell (coordinates truncated, as its ``world2map``
        casts them) with radius ``int(radius / cell_size)`` cells, clipped to the grid."""
        row = int((xy[1] - self.origin[1]) / self.cell_size)
        col = int((xy[0] - self.origin[0]) / self.cell_size)
        offsets = _disk_offsets(int(radius / self.cell_size))
        rows, cols = offsets[0] + row, offsets[1] + col
        keep = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        return rows[keep], cols[keep]

    def any_within(self, mask: np.ndarray, xy: tuple[float, float], radius: float) -> bool:
        """Whether any True cell of ``mask`` has its centre within ``radius`` metres of ``xy``."""
        return self.cells_within(mask, xy, radius).size > 0


@lru_cache(maxsize=16)
def _disk_offsets(radius: int) -> np.ndarray:
    """(2, K) int64 (row, col) offsets of the cells of a filled ``cv2.circle`` of ``radius``."""
    size = 2 * radius + 1
    disk = cv2.circle(np.zeros((size, size), np.uint8), (radius, radius), radius, 1, -1)
    offsets = np.stack(np.nonzero(disk)).astype(np.int64) - radius
    offsets.setflags(write=False)
    return offsets
