"""Depth + pose → bird's-eye-view cells (top-most point per cell).

The projector turns one frame into a :class:`CellObservation`: which map cells
the frame sees, the height of the top-most point in each, and which pixel that
point came from, so perception outputs can be gathered per cell without any
per-pixel Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    """

    max_height_above_camera: float = 0.1
    height_cut: str = "points"

    def __post_init__(self) -> None:
        check_number("max_height_above_camera", self.max_height_above_camera, -2.0, 10.0, "m")
        check_choice("height_cut", self.height_cut, HEIGHT_CUTS)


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
        """Cells seen in a depth image (H, W) metres, 0 = invalid, from camera ``pose``."""
        d = depth.ravel()
        valid = np.flatnonzero(d > 0)
        d = d[valid].astype(np.float64)
        right, down, forward = camera_axes(pose.yaw, pose.pitch)
        # Camera frame (x right, y down, z forward) → world offsets from the camera.
        xc, yc = self._ray_x[valid] * d, self._ray_y[valid] * d
        dx = xc * right[0] + yc * down[0] + d * forward[0]
        dy = xc * right[1] + yc * down[1] + d * forward[1]
        z = pose.position[2] + yc * down[2] + d * forward[2]  # right[2] = 0
        grid = self.grid
        col = np.floor((dx + (pose.position[0] - grid.origin[0])) / grid.cell_size).astype(np.int64)
        row = np.floor((dy + (pose.position[1] - grid.origin[1])) / grid.cell_size).astype(np.int64)
        cut = pose.position[2] + self.config.max_height_above_camera
        keep = (row >= 0) & (row < grid.shape[0]) & (col >= 0) & (col < grid.shape[1])
        if self.config.height_cut == "points":
            keep &= z <= cut
        keep = np.flatnonzero(keep)
        cells = row[keep] * grid.shape[1] + col[keep]
        height = z[keep].astype(np.float32)
        pixel = valid[keep]
        top = self._top_most(cells, height, pixel, np.hypot(dx[keep], dy[keep]).astype(np.float32))
        if self.config.height_cut == "points":
            return top
        low = np.flatnonzero(top.height <= np.float32(cut))
        return CellObservation(top.cells[low], top.height[low], top.distance[low], top.pixel[low])

    def _top_most(
        self, cells: np.ndarray, height: np.ndarray, pixel: np.ndarray, distance: np.ndarray
    ) -> CellObservation:
        """Keep each cell's highest point (ties: the largest pixel index), cells ascending.

        A scatter-max into a scratch map costs O(points) whatever the map's size; the
        scratch cells touched are cleared again before returning.
        """
        if self._scratch_height is None or len(self._scratch_height) != self.grid.size:
            self._scratch_height = np.full(self.grid.size, -np.inf, dtype=np.float32)
            self._scratch_pixel = np.full(self.grid.size, -1, dtype=np.int64)
        top, winner = self._scratch_height, self._scratch_pixel
        np.maximum.at(top, cells, height)
        highest = np.flatnonzero(height == top[cells])
        np.maximum.at(winner, cells[highest], pixel[highest])
        chosen = highest[pixel[highest] == winner[cells[highest]]]
        top[cells] = -np.inf
        winner[cells] = -1
        chosen = chosen[np.argsort(cells[chosen])]
        return CellObservation(
            cells=cells[chosen],
            height=height[chosen],
            distance=distance[chosen],
            pixel=pixel[chosen],
        )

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
