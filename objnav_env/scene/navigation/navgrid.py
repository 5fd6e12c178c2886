"""Navigation grid and geodesic distances from scene geometry.

The grid is a top-down raster of the scene in the world frame: cell ``(row, col)``
covers ``x in [x0 + col*s, x0 + (col+1)*s)`` and ``y in [y0 + row*s, ...)`` with
``s = cell_size`` metres. Obstacles are every non-floor part that reaches into
the robot's height band; their footprints are rasterised conservatively (a part
marks every cell it touches).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from objnav_env.scene.meshes import Part

#: Parts whose lowest point is above this height (metres) do not block the robot.
_MIN_OBSTACLE_Z = 0.02
_NEIGHBOURS = np.array([(0, 1), (1, 0), (1, 1), (1, -1)])


@dataclass(frozen=True)
class NavGridConfig:
    """How to build a navigation grid.

    Attributes:
        cell_size: metres per cell.
        robot_radius: metres.
        robot_height: parts lower than this block the robot, metres.
        collision_margin: extra clearance (metres) beyond the robot radius that a cell
            centre needs to count as collision-free; it must cover the discretisation
            (the robot centre and the obstacle edge may each be ~0.7 cells off a
            cell centre), so keep it >= 1.5 cells.
        planning_margin: extra clearance for the cells the planner uses, metres.
    """

    cell_size: float = 0.05
    robot_radius: float = 0.18
    robot_height: float = 0.9
    collision_margin: float = 0.08
    planning_margin: float = 0.14

    def __post_init__(self) -> None:
        if not (0.005 <= self.cell_size <= 0.5):
            raise ValueError(f"cell_size must be in [0.005, 0.5] m, got {self.cell_size}")
        if self.collision_margin < 1.5 * self.cell_size:
            raise ValueError(
                f"collision_margin ({self.collision_margin} m) must be >= 1.5 cells "
                f"({1.5 * self.cell_size} m) or the robot may clip obstacles"
            )
        if self.planning_margin < self.collision_margin:
            raise ValueError("planning_margin must be >= collision_margin")
        if not (0.0 < self.robot_radius < 2.0):
            raise ValueError(f"robot_radius must be in (0, 2) m, got {self.robot_radius}")


@dataclass(frozen=True)
class NavGrid:
    """A rasterised scene for collision checks and geodesic planning.

    Attributes:
        origin: world (x, y) of the corner of cell (0, 0), metres.
        cell_size: metres per cell.
        floor: (H, W) bool, cells on a floor.
        obstacle: (H, W) bool, cells touched by an obstacle footprint.
        clearance: (H, W) float32, distance from the cell centre to the nearest
            obstacle or non-floor cell, metres.
        config: how it was built.
    """

    origin: tuple[float, float]
    cell_size: float
    floor: np.ndarray
    obstacle: np.ndarray
    clearance: np.ndarray
    config: NavGridConfig

    @property
    def shape(self) -> tuple[int, int]:
        return self.floor.shape  # type: ignore[return-value]

    @cached_property
    def free(self) -> np.ndarray:
        """(H, W) bool: a robot centred in the cell touches nothing."""
        return self.clearance >= self.config.robot_radius + self.config.collision_margin

    @cached_property
    def navigable(self) -> np.ndarray:
        """(H, W) bool: free with the planner's extra margin."""
        return self.clearance >= self.config.robot_radius + self.config.planning_margin

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Map world (..., 2) x, y in metres to integer (..., 2) row, col (unclipped)."""
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.cell_size)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.cell_size)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def cell_to_world(self, rc: np.ndarray) -> np.ndarray:
        """Map (..., 2) row, col to world (..., 2) x, y of the cell centres, metres."""
        rc = np.asarray(rc, dtype=np.float64)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.cell_size
        y = self.origin[1] + (rc[..., 0] + 0.5) * self.cell_size
        return np.stack([x, y], axis=-1)

    def in_bounds(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc)
        return (
            (rc[..., 0] >= 0)
            & (rc[..., 0] < self.shape[0])
            & (rc[..., 1] >= 0)
            & (rc[..., 1] < self.shape[1])
        )

    def is_free(self, xy: Sequence[float]) -> bool:
        """Whether a robot centred at world (x, y) metres touches no obstacle."""
        col = int(np.floor((xy[0] - self.origin[0]) / self.cell_size))
        row = int(np.floor((xy[1] - self.origin[1]) / self.cell_size))
        if not (0 <= row < self.shape[0] and 0 <= col < self.shape[1]):
            return False
        return bool(self.free[row, col])

    def is_free_xy(self, x: float, y: float) -> bool:
        """:meth:`is_free` with separate coordinates (the signature motion checks take)."""
        return self.is_free((x, y))

    def geodesic_distances(
        self, goal_cells: np.ndarray, traversable: np.ndarray | None = None
    ) -> np.ndarray:
        """Geodesic distance (metres) from every cell to the nearest goal cell.

        Args:
            goal_cells: (K, 2) int row, col of goal cells; those outside ``traversable``
                are ignored.
            traversable: (H, W) bool cells a path may use; defaults to :attr:`free`.

        Returns:
            (H, W) float32 distances over the 8-connected grid; ``inf`` where no path
            exists or outside ``traversable``.
        """
        traversable = self.free if traversable is None else traversable
        return geodesic_field(traversable, goal_cells, self.cell_size)


def geodesic_field(
    traversable: np.ndarray,
    goal_cells: np.ndarray,
    cell_size: float,
    cost: np.ndarray | None = None,
) -> np.ndarray:
    """Multi-source Dijkstra over an 8-connected boolean grid (see :meth:`NavGrid.geodesic_distances`).

    Args:
        traversable: (H, W) bool cells a path may use.
        goal_cells: (K, 2) row, col of the sources.
        cell_size: metres per cell.
        cost: optional (H, W) float multiplier >= 1 of the length of steps through each
            cell; the result is then a cost-to-go rather than a distance.
    """
    height, width = traversable.shape
    goal_cells = np.asarray(goal_cells, dtype=np.int64).reshape(-1, 2)
    result = np.full((height, width), np.inf, dtype=np.float32)
    if len(goal_cells) == 0:
        return result
    index = np.full((height, width), -1, dtype=np.int64)
    rows, cols = np.nonzero(traversable)
    index[rows, cols] = np.arange(len(rows))
    sources, targets, weights = [], [], []
    for dr, dc in _NEIGHBOURS:
        r2, c2 = rows + dr, cols + dc
        ok = (r2 >= 0) & (r2 < height) & (c2 >= 0) & (c2 < width)
        ok[ok] &= traversable[r2[ok], c2[ok]]
        if dr != 0 and dc != 0:  # no corner cutting past obstacles
            ok[ok] &= traversable[rows[ok], c2[ok]] & traversable[r2[ok], cols[ok]]
        sources.append(index[rows[ok], cols[ok]])
        targets.append(index[r2[ok], c2[ok]])
        length = np.full(ok.sum(), np.hypot(dr, dc) * cell_size)
        if cost is not None:
            length *= (cost[rows[ok], cols[ok]] + cost[r2[ok], c2[ok]]) / 2.0
        weights.append(length)
    n = len(rows)
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(sources), np.concatenate(targets))), shape=(n, n)
    ).tocsr()
    goal_index = index[goal_cells[:, 0], goal_cells[:, 1]] if n else np.empty(0, dtype=np.int64)
    goal_index = np.unique(goal_index[goal_index >= 0])
    if len(goal_index) == 0:
        return result
    distances = dijkstra(graph, directed=False, indices=goal_index, min_only=True)
    result[rows, cols] = distances.astype(np.float32)
    return result


def footprint_mask(
    triangles: np.ndarray, origin: tuple[float, float], cell_size: float, shape: tuple[int, int]
) -> np.ndarray:
    """Rasterise the top-down projection of triangles onto a grid, conservatively.

    The projection of a closed mesh is the union of its triangles' projections, so
    this is exact for any shape (no convex hulls). Every cell whose square meets a
    projected triangle is marked.

    Args:
        triangles: (T, 3, 3) world-frame triangle vertices, metres.
        origin: world (x, y) of the corner of cell (0, 0), metres.
        cell_size: metres per cell.
        shape: (rows, cols) of the grid.
    """
    sub = 4  # rasterise at 4x sub-resolution, then mark cells holding a covered sub-cell
    mask = np.zeros(shape, dtype=bool)
    if not len(triangles):
        return mask
    pix = (triangles[:, :, :2] - np.asarray(origin)) * (sub / cell_size)
    points = np.round(pix * 16).astype(np.int32)  # cv2 points are (x=col, y=row), 4 fraction bits
    # Only the window of cells the triangles can touch (one cell of margin for the dilation
    # below) is rasterised; shifting by whole sub-pixels leaves cv2's rasterisation unchanged.
    low = np.floor(points.reshape(-1, 2).min(axis=0) / (16 * sub)).astype(int) - 1
    high = np.floor(points.reshape(-1, 2).max(axis=0) / (16 * sub)).astype(int) + 2
    c0, r0 = np.maximum(low, 0)
    c1, r1 = min(high[0], shape[1]), min(high[1], shape[0])
    if c0 >= c1 or r0 >= r1:
        return mask
    fine = np.zeros(((r1 - r0) * sub, (c1 - c0) * sub), dtype=np.uint8)
    polygons = list(points - np.array([c0, r0], dtype=np.int32) * (16 * sub))
    # One fill per triangle: fillPoly over many polygons cancels where they overlap.
    for polygon in polygons:
        cv2.fillConvexPoly(fine, polygon, 1, lineType=cv2.LINE_8, shift=4)
    cv2.polylines(fine, polygons, True, 1, lineType=cv2.LINE_8, shift=4)
    # cv2 fills sub-pixels whose integer corner lies inside; growing by one sub-pixel marks
    # every sub-pixel a triangle touches at all.
    fine = cv2.dilate(fine, np.ones((3, 3), np.uint8))
    mask[r0:r1, c0:c1] = fine.reshape(r1 - r0, sub, c1 - c0, sub).max(axis=(1, 3)).astype(bool)
    return mask


def _triangles(meshes: Sequence) -> np.ndarray:
    if not meshes:
        return np.zeros((0, 3, 3))
    return np.concatenate([np.asarray(m.triangles) for m in meshes])


def build_navgrid(parts: Sequence[Part], config: NavGridConfig = NavGridConfig()) -> NavGrid:
    """Rasterise scene parts into a :class:`NavGrid`.

    Floors are the parts of category ``floor``; obstacles are all other parts whose
    z range overlaps ``[0.02, robot_height]`` metres.
    """
    floors = _triangles([p.mesh for p in parts if p.category == "floor"])
    if not len(floors):
        raise ValueError("a scene needs at least one floor part to build a navigation grid")
    others = _triangles([p.mesh for p in parts if p.category != "floor"])
    # A triangle blocks the robot if its z range overlaps the robot's height band.
    z = others[:, :, 2]
    obstacles = others[(z.max(axis=1) > _MIN_OBSTACLE_Z) & (z.min(axis=1) < config.robot_height)]
    lo = floors[:, :, :2].reshape(-1, 2).min(axis=0) - 0.5
    hi = floors[:, :, :2].reshape(-1, 2).max(axis=0) + 0.5
    shape = tuple(int(n) for n in np.ceil((hi - lo) / config.cell_size)[::-1])
    origin = (float(lo[0]), float(lo[1]))
    # Floor cells must be fully covered: erode the conservative floor raster by one cell.
    floor = ndimage.binary_erosion(
        footprint_mask(floors, origin, config.cell_size, shape), iterations=1
    )
    obstacle = footprint_mask(obstacles, origin, config.cell_size, shape)
    blocked = obstacle | ~floor
    clearance = ndimage.distance_transform_edt(~blocked) * config.cell_size
    return NavGrid(origin, config.cell_size, floor, obstacle, clearance.astype(np.float32), config)
