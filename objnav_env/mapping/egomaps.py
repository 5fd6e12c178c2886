"""Ego-centric crops of the map: what a learned policy sees.

Two square crops centred on the agent and rotated so the agent faces up (row 0 is
ahead): a local one (about 3 m) for obstacles and a global one (about 15 m) for where to
go. Each output pixel takes the maximum over the map cells it covers (sub-samples on a
regular lattice), so a small target never vanishes from the coarse global crop. Channels,
uint8 in {0, 255} (uncertainty scaled to 0..255):

- ``free``: explored cells that are not occupied;
- ``occupied``: cells whose highest point is above the obstacle height (walls, furniture,
  also the target);
- ``target``: cells the method shows as the episode's target (or only those its found rule
  accepts, ``target_layer="accepted"``);
- ``uncertainty`` (optional): the method's map uncertainty, 0 where it has none.

With ``belief=True`` the crops show what the method believes instead of one target
layer (:class:`~objnav_env.mapping.methods.base.Belief`): ``free``, ``occupied``,
``accepted`` (target cells the found rule accepts), ``candidate`` (target evidence it refuses
so far: too uncertain, too few views, below a threshold), ``rejected`` (cells judged not the
target, e.g. hits/views' blacklist) and ``uncertainty``. Methods without a notion fill what
they have (``latest`` has no candidates, only hits/views rejects, label-only methods have
uncertainty 0).

Unexplored cells are 0 in every channel. The crops are a pure function of the map
read-outs and the pose, so a policy trained on ground truth runs on any method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.core.compiled import compiled
from objnav_env.core.validation import check_flag, check_int, check_number
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import Belief

#: What the ``target`` channel can show (:attr:`EgoMapConfig.target_layer`).
TARGET_LAYERS = ("mapped", "accepted")


@dataclass(frozen=True)
class EgoMapConfig:
    """Attributes:
    local_size: side of the local crop, metres.
    global_size: side of the global crop, metres.
    pixels: side of each crop, pixels.
    uncertainty: add the uncertainty channel.
    belief: show the method's belief (accepted / candidate / rejected target cells and
        the uncertainty) instead of one target channel.
    frontier_hint: append the frontier planner's plan to the ``task`` vector (see
        :mod:`objnav_env.envs.observations`).
    direction_bins: 0, or the number of bearing bins of a ``direction`` observation: the
        ground-truth direction of the shortest path to the target, one-hot over equal
        bins (privileged; a training signal, see :mod:`objnav_env.envs.observations`).
        The paper's agent uses 12 (30-degree bins).
    target_layer: what the ``target`` channel shows: ``"mapped"``, every cell the method
        shows as the target (the default, as the paper's agent sees it), or ``"accepted"``,
        only the cells its found rule accepts now. With ground truth the two are the same,
        so a policy trained on ground truth runs on either.
    """

    local_size: float = 3.0
    global_size: float = 15.0
    pixels: int = 64
    uncertainty: bool = False
    belief: bool = False
    frontier_hint: bool = False
    direction_bins: int = 0
    target_layer: str = "mapped"

    def __post_init__(self) -> None:
        for name in ("local_size", "global_size"):
            check_number(f"EgoMapConfig.{name}", getattr(self, name), 0.5, 50.0, "m")
        check_int("EgoMapConfig.pixels", self.pixels, 8, 256)
        for name in ("uncertainty", "belief", "frontier_hint"):
            check_flag(f"EgoMapConfig.{name}", getattr(self, name))
        if self.direction_bins != 0:
            check_int("EgoMapConfig.direction_bins (0 for none)", self.direction_bins, 4, 72)
        if self.target_layer not in TARGET_LAYERS:
            raise ValueError(
                f"EgoMapConfig.target_layer must be one of {TARGET_LAYERS}, got {self.target_layer!r}"
            )
        if self.belief and self.target_layer != "mapped":
            raise ValueError(
                "EgoMapConfig: belief maps show accepted and candidate cells in their own "
                "channels; leave target_layer='mapped'"
            )
        if self.belief and self.uncertainty:
            raise ValueError(
                "EgoMapConfig: belief maps always carry the uncertainty; leave uncertainty=False"
            )

    @property
    def channels(self) -> tuple[str, ...]:
        if self.belief:
            return BELIEF_CHANNELS
        return ("free", "occupied", "target") + (("uncertainty",) if self.uncertainty else ())

    @property
    def has_uncertainty(self) -> bool:
        return self.channels[-1] == "uncertainty"


#: Channels of the belief crops.
BELIEF_CHANNELS = ("free", "occupied", "accepted", "candidate", "rejected", "uncertainty")


class EgoMaps:
    """Crops one map grid around poses.

    Args:
        config: crop sizes.
        grid: the map grid (world frame, metres).
    """

    def __init__(self, config: EgoMapConfig, grid: MapGrid) -> None:
        self.config = config
        self.grid = grid
        self._offsets = {
            name: self._lattice(size)
            for name, size in (("local", config.local_size), ("global", config.global_size))
        }

    def _lattice(self, size: float) -> tuple[np.ndarray, np.ndarray]:
        """Agent-frame sample offsets, metres: forward (n·s,) down the rows (row 0 is ahead) and
        right (n·s,) along the columns; each output pixel covers s × s samples of the lattice,
        s = ceil(pixel side / cell side), so that every cell under a pixel is read."""
        n = self.config.pixels
        pixel = size / n
        sub = max(int(np.ceil(pixel / self.grid.cell_size)), 1)
        fine = (np.arange(n * sub) + 0.5) * (pixel / sub) - size / 2  # centred on the agent
        return -fine, fine

    def __call__(
        self,
        pose: tuple[float, float, float],
        explored: np.ndarray,
        occupied: np.ndarray,
        target: np.ndarray | None,
        uncertainty: np.ndarray | None = None,
        belief: Belief | None = None,
    ) -> dict[str, np.ndarray]:
        """The crops at world ``pose`` (x, y metres, yaw radians) from (H, W) map read-outs.

        Args:
            pose: the agent's pose, world frame.
            explored, occupied: (H, W) bool geometry read-outs.
            target: (H, W) bool cells shown as the target (unused with ``belief`` crops).
            uncertainty: (H, W) float map uncertainty in [0, 1] (unused with ``belief`` crops).
            belief: the method's belief, required by ``belief`` crops.

        Returns:
            ``{"local": (C, n, n) uint8, "global": (C, n, n) uint8}``.
        """
        x, y, yaw = pose
        c, s = np.cos(yaw), np.sin(yaw)
        grid = self.grid
        n = self.config.pixels
        if self.config.belief:
            if belief is None:
                raise ValueError("belief ego maps need the method's belief")
            layers = [
                explored & ~occupied,
                occupied,
                belief.accepted,
                belief.candidate,
                belief.rejected,
            ]
            uncertainty = belief.uncertainty
        else:
            assert target is not None, "target layer missing"
            layers = [explored & ~occupied, occupied, target]
        # The layers as bits of one uint8 per cell; the extra last cell (all zero) stands for
        # every sample off the map.
        packed = np.zeros(grid.size + 1, np.uint8)
        for bit, layer in enumerate(layers):
            packed[:-1] |= layer.ravel().astype(np.uint8) << bit
        u_flat = _NO_VALUES
        if self.config.has_uncertainty:
            u_flat = np.zeros(grid.size + 1, np.float32)
            if uncertainty is not None:
                u_flat[:-1] = np.where(explored, uncertainty, 0.0).ravel()
        bits = np.arange(len(layers), dtype=np.uint8)[:, None, None]
        height, width = grid.shape
        crops = {}
        for name, (forward, right) in self._offsets.items():
            pooled_bits = np.empty((n, n), np.uint8)
            pooled_values = np.empty((n, n) if u_flat.size else (0, 0), np.float32)
            _crop_kernel()(
                packed,
                u_flat,
                height,
                width,
                float(grid.origin[0]),
                float(grid.origin[1]),
                float(grid.cell_size),
                x + forward * c,
                y + forward * s,
                right * s,
                right * c,
                pooled_bits,
                pooled_values,
            )
            image = ((pooled_bits[None] >> bits) & 1) * np.uint8(255)
            if u_flat.size:
                image = np.concatenate(
                    [image, np.round(255 * pooled_values)[None].astype(np.uint8)]
                )
            crops[name] = image
        return crops


#: The kernel's ``values`` when there is no uncertainty channel.
_NO_VALUES = np.zeros(0, np.float32)


def _pooled_crop(
    packed: np.ndarray,
    values: np.ndarray,
    height: int,
    width: int,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    row_x: np.ndarray,
    row_y: np.ndarray,
    col_x: np.ndarray,
    col_y: np.ndarray,
    pooled_bits: np.ndarray,
    pooled_values: np.ndarray,
) -> None:
    """One crop, every lattice sample looked up and pooled in one pass (compiled by numba).

    The lattice is separable: sample (i, j) lies at world x = row_x[i] + col_x[j] and
    y = row_y[i] - col_y[j] (metres), over N × N samples for n × n pixels of N / n × N / n
    samples each. Its cell is floor((x − origin_x) / cell_size) (column) and the same in y
    (row), in float64 with exactly the operations and order of a direct numpy evaluation, so
    the same cells bit for bit; samples off the (height, width) grid read the extra cell at
    index height · width. Each pixel takes the OR of ``packed`` (layer bits per cell) into
    ``pooled_bits`` (n, n) and, when ``values`` is not empty, the maximum of ``values`` into
    ``pooled_values`` (n, n).
    """
    n = pooled_bits.shape[0]
    count = row_x.size
    sub = count // n
    size = height * width
    with_values = values.size > 0
    column = np.empty(count)
    row = np.empty(count)
    index = np.empty(count, np.int64)
    columns, rows = float(width), float(height)
    for pixel_row in range(n):
        for pixel_column in range(n):
            pooled_bits[pixel_row, pixel_column] = 0
            if with_values:
                pooled_values[pixel_row, pixel_column] = 0.0
        for i in range(pixel_row * sub, pixel_row * sub + sub):
            # Three simple loops (vectorised by LLVM) rather than one with every step.
            for j in range(count):
                column[j] = np.floor(((row_x[i] + col_x[j]) - origin_x) / cell_size)
            for j in range(count):
                row[j] = np.floor(((row_y[i] - col_y[j]) - origin_y) / cell_size)
            for j in range(count):
                inside = (column[j] >= 0.0) & (column[j] < columns)
                inside &= (row[j] >= 0.0) & (row[j] < rows)
                index[j] = np.int64(row[j] * columns + column[j]) if inside else size
            for pixel_column in range(n):
                combined = pooled_bits[pixel_row, pixel_column]
                for j in range(pixel_column * sub, pixel_column * sub + sub):
                    combined |= packed[index[j]]
                pooled_bits[pixel_row, pixel_column] = combined
                if with_values:
                    largest = pooled_values[pixel_row, pixel_column]
                    for j in range(pixel_column * sub, pixel_column * sub + sub):
                        largest = max(largest, values[index[j]])
                    pooled_values[pixel_row, pixel_column] = largest


#: :func:`_pooled_crop` compiled on first use (:func:`~objnav_env.core.compiled.compiled`).
_crop_kernel = compiled(_pooled_crop)
