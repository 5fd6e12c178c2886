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
        self._work: dict[str, tuple[np.ndarray, ...]] = {}

    def _lattice(self, size: float) -> tuple[np.ndarray, np.ndarray, int]:
        """Agent-frame sample offsets, metres: forward (n·s,) down the rows (row 0 is ahead) and
        right (n·s,) along the columns; each output pixel covers s × s samples of the lattice."""
        n = self.config.pixels
        pixel = size / n
        sub = max(int(np.ceil(pixel / self.grid.cell_size)), 1)
        fine = (np.arange(n * sub) + 0.5) * (pixel / sub) - size / 2  # centred on the agent
        return -fine, fine, sub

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
        # One gather per crop: the layers as bits of one uint8 per cell, OR-ed over each pixel's
        # sub-samples; the extra last cell (all zero) stands for every sample off the map.
        packed = np.zeros(grid.size + 1, np.uint8)
        for bit, layer in enumerate(layers):
            packed[:-1] |= layer.ravel().astype(np.uint8) << bit
        u_flat = None
        if self.config.has_uncertainty:
            u_flat = np.zeros(grid.size + 1, np.float32)
            if uncertainty is not None:
                u_flat[:-1] = np.where(explored, uncertainty, 0.0).ravel()
        bits = np.arange(len(layers), dtype=np.uint8)[:, None, None]
        crops = {}
        for name, (forward, right, sub) in self._offsets.items():
            index = self._sample_index(name, x + forward * c, y + forward * s, right * s, right * c)
            pixels = _block_pool(packed[index], n, sub, np.bitwise_or)
            image = ((pixels[None] >> bits) & 1) * np.uint8(255)
            if u_flat is not None:
                u = _block_pool(u_flat[index], n, sub, np.maximum)
                image = np.concatenate([image, np.round(255 * u)[None].astype(np.uint8)])
            crops[name] = image
        return crops

    def _sample_index(
        self, name: str, row_x: np.ndarray, row_y: np.ndarray, col_x: np.ndarray, col_y: np.ndarray
    ) -> np.ndarray:
        """(N, N) flat cell index of each lattice sample of crop ``name``, ``grid.size`` (the
        all-zero extra cell) where it falls off the map. The lattice is separable: world
        x = row_x + col_x and y = row_y - col_y over (rows, columns), metres.

        The arithmetic is the same float64 operations in the same order as a direct evaluation
        (so the same cells, bit for bit), in buffers kept between calls: fresh 0.8 MB arrays on
        every step cost more in page faults than the arithmetic itself.
        """
        grid = self.grid
        height, width = grid.shape
        size = row_x.size
        work = self._work.get(name)
        if work is None:
            work = self._work[name] = (
                np.empty((size, size)),
                np.empty((size, size)),
                np.empty((size, size), bool),
                np.empty((size, size), bool),
                np.empty((size, size), np.intp),
            )
        wx, wy, inside, test, index = work
        np.add(row_x[:, None], col_x[None, :], out=wx)
        np.subtract(row_y[:, None], col_y[None, :], out=wy)
        for values, origin, cells, in_range in ((wx, 0, width, inside), (wy, 1, height, test)):
            values -= grid.origin[origin]
            values /= grid.cell_size
            np.floor(values, out=values)  # whole cells: exact in float64 from here on
            np.greater_equal(values, 0.0, out=in_range)
            in_range &= values < cells
        inside &= test
        wy *= width
        wy += wx  # row · width + column, exact: integers far below 2**53
        np.copyto(index, wy, casting="unsafe")
        index[~inside] = grid.size
        return index


def _block_pool(samples: np.ndarray, n: int, sub: int, combine: np.ufunc) -> np.ndarray:
    """(n, n) ``combine`` (``np.bitwise_or``, ``np.maximum``) over each ``sub`` × ``sub`` block of
    (n·sub, n·sub) ``samples``: one call per block row and column (2·sub array operations;
    ``reduce`` over two strided axes of a small block was 5x slower at 128-px crops)."""
    blocks = samples.reshape(n * sub, n, sub)
    columns = blocks[:, :, 0].copy()
    for offset in range(1, sub):
        combine(columns, blocks[:, :, offset], out=columns)
    rows = columns.reshape(n, sub, n)
    pooled = rows[:, 0].copy()
    for offset in range(1, sub):
        combine(pooled, rows[:, offset], out=pooled)
    return pooled
