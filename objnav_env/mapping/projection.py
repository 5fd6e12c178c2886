"""Depth + pose → bird's-eye-view cells (top-most point per cell).

The projector turns one frame into a :class:`CellObservation`: which map cells
the frame sees, the height of the top-most point in each, and which pixel that
point came from, so perception outputs can be gathered per cell without any
per-pixel Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.core.compiled import compiled
from objnav_env.core.frame import CameraIntrinsics, CameraPose, camera_axes
from objnav_env.core.validation import check_choice, check_number
from objnav_env.mapping.grid import MapGrid
from objnav_env.perception.base import PerceptionOutput
from objnav_env.perception.calibration import normalized_entropy, softmax


@dataclass(frozen=True)
class CellObservation:
    """What one frame says about the map.

    Attributes:
        cells: (N,) int64 flat indices (row * cols + col) of the observed cells, unique.
        height: (N,) float32 height of the top-most point in each cell, metres above floor.
        distance: (N,) float32 horizontal distance from the camera to the cell's point, metres.
        pixel: (N,) int64 flat pixel index (v * W + u) of that top-most point.
        labels: (N,) uint8 env category of that point, or None before gathering.
        probabilities: (N, C) float32 class probabilities, or None.
        uncertainty: (N,) float32 normalised entropy in [0, 1], or None.
        class_to_category: (C,) env category index of each probability column, or None.
    """

    cells: np.ndarray
    height: np.ndarray
    distance: np.ndarray
    pixel: np.ndarray
    labels: np.ndarray | None = None
    probabilities: np.ndarray | None = None
    uncertainty: np.ndarray | None = None
    class_to_category: np.ndarray | None = None


#: Where the height cut applies: to every point before each cell's top-most point is chosen
#: (``"points"``, ours), or to that top-most point (``"cells"``, the paper's released code:
#: a cell whose highest point is above the cut drops out of the frame).
HEIGHT_CUTS = ("points", "cells")

#: Which of a cell's equally high points it keeps: the one of the largest pixel index
#: (``"last"``, ours) or of the smallest (``"first"``, the released projection's group-by argmax).
HEIGHT_TIES = ("last", "first")


@dataclass(frozen=True)
class ProjectionConfig:
    """Which points enter the map.

    Attributes:
        max_height_above_camera: points higher than camera height + this are dropped, metres
            (the paper keeps points below camera height + 0.1 m).
        height_cut: ``"points"`` (default: drop the high points, keep each cell's highest
            remaining one) or ``"cells"`` (the released code, ``mapper.py`` lines 319–335: pick
            each cell's highest point first and drop the cell if it is above the cut, so a
            tall object loses its cells), see :data:`HEIGHT_CUTS`.
        ties: which of a cell's equally high points gives its pixel (flat tops have many):
            ``"last"`` (default, the largest pixel index) or ``"first"`` (the smallest, as the
            released projection chooses), see :data:`HEIGHT_TIES`.
    """

    max_height_above_camera: float = 0.1
    height_cut: str = "points"
    ties: str = "last"

    def __post_init__(self) -> None:
        check_number("max_height_above_camera", self.max_height_above_camera, -2.0, 10.0, "m")
        check_choice("height_cut", self.height_cut, HEIGHT_CUTS)
        check_choice("ties", self.ties, HEIGHT_TIES)


class Projector:
    """Projects frames of one camera into one map grid.

    Args:
        grid: the map grid (world frame).
        intrinsics: camera intrinsics.
        config: point filter settings.
    """

    def __init__(
        self,
        grid: MapGrid,
        intrinsics: CameraIntrinsics,
        config: ProjectionConfig = ProjectionConfig(),
    ):
        self.grid = grid
        self.intrinsics = intrinsics
        self.config = config
        v, u = np.mgrid[: intrinsics.height, : intrinsics.width].astype(np.float32)
        # Per-pixel ray in the camera frame (x right, y down, z forward) at unit depth.
        self._ray_x = ((u - intrinsics.cx) / intrinsics.fx).ravel()
        self._ray_y = ((v - intrinsics.cy) / intrinsics.fy).ravel()
        self._scratch_height: np.ndarray | None = None
        self._scratch_pixel: np.ndarray | None = None

    def project(self, depth: np.ndarray, pose: CameraPose) -> CellObservation:
        """Cells seen in a depth image (H, W) metres, 0 = invalid, from camera ``pose``.

        Every valid pixel's point is placed in the world (float64), binned into its cell and,
        with the ``"points"`` height cut, dropped above the cut; each cell keeps its highest
        point (ties: the largest pixel index, or the smallest with ``ties="first"``), cells ascending. One compiled pass
        (:func:`_top_points`) does it for every pixel, in the arithmetic and order of a numpy
        evaluation of the same formulas, so the cells are the same bit for bit.
        """
        grid = self.grid
        if self._scratch_height is None or len(self._scratch_height) != grid.size:
            # Each cell's highest point so far and its pixel, cleared again after every frame.
            self._scratch_height = np.full(grid.size, -np.inf, dtype=np.float32)
            self._scratch_pixel = np.full(grid.size, -1, dtype=np.int64)
        right, down, forward = camera_axes(pose.yaw, pose.pitch)
        position = np.asarray(pose.position, dtype=np.float64)
        cut = pose.position[2] + self.config.max_height_above_camera
        pixels = depth.size
        cells = np.empty(pixels, np.int64)
        height = np.empty(pixels, np.float32)
        pixel = np.empty(pixels, np.int64)
        offsets = np.empty((2, pixels), np.float64)
        count = _top_points_kernel()(
            np.ascontiguousarray(depth, dtype=np.float32).ravel(),
            self._ray_x,
            self._ray_y,
            np.asarray(right, dtype=np.float64),
            np.asarray(down, dtype=np.float64),
            np.asarray(forward, dtype=np.float64),
            position,
            position[0] - grid.origin[0],
            position[1] - grid.origin[1],
            float(grid.cell_size),
            grid.shape[0],
            grid.shape[1],
            float(cut),
            self.config.height_cut == "points",
            self.config.ties == "last",
            self._scratch_height,
            self._scratch_pixel,
            cells,
            height,
            pixel,
            offsets,
        )
        distance = np.hypot(offsets[0, :count], offsets[1, :count]).astype(np.float32)
        top = CellObservation(cells[:count], height[:count], distance, pixel[:count])
        if self.config.height_cut == "points":
            return top
        low = np.flatnonzero(top.height <= np.float32(cut))
        return CellObservation(top.cells[low], top.height[low], top.distance[low], top.pixel[low])

    @staticmethod
    def gather(
        cells: CellObservation,
        output: PerceptionOutput,
        temperature: float = 1.0,
        probabilities: bool = True,
    ) -> CellObservation:
        """Attach the perception output at each cell's pixel (labels, and probabilities if any).

        Args:
            cells: a projected observation.
            output: the perception output of the same frame.
            temperature: logits are divided by it before the softmax (1.0: uncalibrated);
                :class:`~objnav_env.mapping.pipeline.MapPipeline` chooses it.
            probabilities: also gather probabilities and uncertainty (when the output has
                logits); False skips the softmax for label-only consumers.
        """
        labels = output.labels.ravel()[cells.pixel]
        if output.logits is None or not probabilities:
            return CellObservation(cells.cells, cells.height, cells.distance, cells.pixel, labels)
        classes = output.logits.shape[0]
        probabilities = softmax(
            output.logits.reshape(classes, -1)[:, cells.pixel].T, temperature, axis=1
        )
        uncertainty = normalized_entropy(probabilities, axis=1).astype(np.float32)
        return CellObservation(
            cells.cells,
            cells.height,
            cells.distance,
            cells.pixel,
            labels,
            probabilities.astype(np.float32, copy=False),
            uncertainty,
            output.class_to_category,
        )


def _top_points(
    depth: np.ndarray,
    ray_x: np.ndarray,
    ray_y: np.ndarray,
    right: np.ndarray,
    down: np.ndarray,
    forward: np.ndarray,
    position: np.ndarray,
    column_offset: float,
    row_offset: float,
    cell_size: float,
    rows: int,
    columns: int,
    cut: float,
    cut_points: bool,
    last_wins: bool,
    scratch_height: np.ndarray,
    scratch_pixel: np.ndarray,
    cells: np.ndarray,
    height: np.ndarray,
    pixel: np.ndarray,
    offsets: np.ndarray,
) -> int:
    """Each observed cell's highest point, cells ascending (compiled by numba); returns N.

    Pixel p with depth d > 0 (metres, float32 → float64) has camera-frame point
    (ray_x[p]·d, ray_y[p]·d, d) (x right, y down, z forward), world offsets from the camera
    dx = x·right₀ + y·down₀ + d·forward₀ (dy alike) and height z = position₂ + y·down₂ + d·forward₂,
    each summed left to right as numpy would. Its cell is (floor((dy + row_offset) / cell_size),
    floor((dx + column_offset) / cell_size)) on the (rows, columns) grid; points off it, and
    with ``cut_points`` points with z > ``cut``, are dropped. ``scratch_height`` (float32, −inf)
    and ``scratch_pixel`` (int64, −1), one entry per grid cell, hold each cell's best point by
    (height, pixel), the pixel breaking height ties (the largest with ``last_wins``, else the
    smallest), and are left cleared. Writes N cells, float32 heights, pixels and the
    (dx, dy) offsets of the chosen points into the first N entries of the outputs.
    """
    touched = 0
    for p in range(depth.size):
        if not depth[p] > 0.0:  # 0 (invalid) and NaN
            continue
        d = np.float64(depth[p])
        x = np.float64(ray_x[p]) * d
        y = np.float64(ray_y[p]) * d
        dx = x * right[0] + y * down[0] + d * forward[0]
        dy = x * right[1] + y * down[1] + d * forward[1]
        z = position[2] + y * down[2] + d * forward[2]
        column = np.floor((dx + column_offset) / cell_size)
        row = np.floor((dy + row_offset) / cell_size)
        if not (row >= 0.0 and row < rows and column >= 0.0 and column < columns):
            continue
        if cut_points and not z <= cut:
            continue
        cell = np.int64(row) * columns + np.int64(column)
        point_height = np.float32(z)
        best = scratch_height[cell]
        if scratch_pixel[cell] < 0:
            cells[touched] = cell  # first point in this cell
            touched += 1
        if point_height > best or (last_wins and point_height == best and p > scratch_pixel[cell]):
            scratch_height[cell] = point_height
            scratch_pixel[cell] = p
    order = np.sort(cells[:touched])
    for index in range(touched):
        cell = order[index]
        chosen = scratch_pixel[cell]
        cells[index] = cell
        height[index] = scratch_height[cell]
        pixel[index] = chosen
        scratch_height[cell] = -np.inf
        scratch_pixel[cell] = -1
    # The chosen points' offsets, recomputed exactly as above.
    for index in range(touched):
        p = pixel[index]
        d = np.float64(depth[p])
        x = np.float64(ray_x[p]) * d
        y = np.float64(ray_y[p]) * d
        offsets[0, index] = x * right[0] + y * down[0] + d * forward[0]
        offsets[1, index] = x * right[1] + y * down[1] + d * forward[1]
    return touched


#: :func:`_top_points` compiled on first use (:func:`~objnav_env.core.compiled.compiled`).
_top_points_kernel = compiled(_top_points)
