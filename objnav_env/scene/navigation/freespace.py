"""Coarse 2-D free-space grid of a scene (for generation checks and tests).

Obstacles are wall boxes and object footprints (the axis-aligned bounding box of
each object's rotated size box; door frames contribute only their two jambs),
inflated by a clearance radius. A cell is free when its centre is outside every
inflated obstacle. Frames: world x/y, metres; grid index ``[row, col]`` with
``row`` along y and ``col`` along x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from objnav_env.scene.furniture.catalog import DOOR_JAMB_WIDTH
from objnav_env.scene.spec import ObjectSpec, Scene, Wall

Rect = tuple[float, float, float, float]  # (xmin, ymin, xmax, ymax), world metres

#: 4-connectivity for labelling (a robot cannot squeeze diagonally between cells).
_FOUR = ndimage.generate_binary_structure(2, 1)


def footprint(position: tuple[float, ...], yaw: float, size: tuple[float, ...]) -> Rect:
    """Axis-aligned bounding rectangle of a yawed size box, world metres."""
    c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
    hx = 0.5 * (c * size[0] + s * size[1])
    hy = 0.5 * (s * size[0] + c * size[1])
    return (position[0] - hx, position[1] - hy, position[0] + hx, position[1] + hy)


def object_obstacles(obj: ObjectSpec) -> list[Rect]:
    """Obstacle rectangles of an object: its footprint, or a door frame's two jambs."""
    if obj.category != "door_frame":
        return [footprint(obj.position, obj.yaw, obj.size)]
    half = obj.size[0] / 2 - DOOR_JAMB_WIDTH / 2
    along = np.array([np.cos(obj.yaw), np.sin(obj.yaw)])
    jamb = (DOOR_JAMB_WIDTH, obj.size[1], obj.size[2])
    return [
        footprint(
            (obj.position[0] + k * half * along[0], obj.position[1] + k * half * along[1]),
            obj.yaw,
            jamb,
        )
        for k in (-1.0, 1.0)
    ]


def wall_rect(wall: Wall) -> Rect:
    """Bounding rectangle of a wall box (exact for axis-aligned walls), world metres."""
    (x0, y0), (x1, y1) = wall.start, wall.end
    length = float(np.hypot(x1 - x0, y1 - y0))
    yaw = float(np.arctan2(y1 - y0, x1 - x0))
    return footprint(((x0 + x1) / 2, (y0 + y1) / 2), yaw, (length, wall.thickness))


@dataclass
class FreeSpaceGrid:
    """A boolean occupancy grid (mutable: obstacles can be added while generating).

    Attributes:
        origin: world (x, y) of the corner of cell [0, 0], metres.
        cell: cell side, metres.
        inflate: clearance added around every obstacle, metres.
        blocked: (rows, cols) bool, True where a cell centre is inside an inflated obstacle.
    """

    origin: tuple[float, float]
    cell: float
    inflate: float
    blocked: np.ndarray

    @classmethod
    def empty(cls, bounds: Rect, cell: float, inflate: float) -> FreeSpaceGrid:
        """An obstacle-free grid covering ``bounds`` (world metres)."""
        cols = int(np.ceil((bounds[2] - bounds[0]) / cell))
        rows = int(np.ceil((bounds[3] - bounds[1]) / cell))
        return cls((bounds[0], bounds[1]), cell, inflate, np.zeros((rows, cols), dtype=bool))

    @property
    def free(self) -> np.ndarray:
        """(rows, cols) bool, True where the robot centre may be."""
        return ~self.blocked

    def window(self, rect: Rect, pad: float = 0.0) -> tuple[slice, slice]:
        """Slices of the cells whose centres lie inside ``rect`` grown by ``pad``."""
        ox, oy = self.origin
        c0 = int(np.ceil((rect[0] - pad - ox) / self.cell - 0.5))
        c1 = int(np.floor((rect[2] + pad - ox) / self.cell - 0.5)) + 1
        r0 = int(np.ceil((rect[1] - pad - oy) / self.cell - 0.5))
        r1 = int(np.floor((rect[3] + pad - oy) / self.cell - 0.5)) + 1
        rows, cols = self.blocked.shape
        return slice(max(r0, 0), max(min(r1, rows), 0)), slice(max(c0, 0), max(min(c1, cols), 0))

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the cell containing world point (x, y)."""
        return int((y - self.origin[1]) // self.cell), int((x - self.origin[0]) // self.cell)

    def add(self, rect: Rect) -> None:
        """Block the cells covered by ``rect`` inflated by :attr:`inflate`."""
        self.blocked[self.window(rect, self.inflate)] = True

    def with_obstacle(self, rect: Rect) -> np.ndarray:
        """A copy of :attr:`blocked` with one more inflated obstacle."""
        out = self.blocked.copy()
        out[self.window(rect, self.inflate)] = True
        return out

    def labels(self, blocked: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """4-connected components of the free cells: (label array, count)."""
        b = self.blocked if blocked is None else blocked
        return ndimage.label(~b, structure=_FOUR)

    def any_free(self, rect: Rect, pad: float = 0.0, blocked: np.ndarray | None = None) -> bool:
        """Whether some cell centre inside ``rect`` grown by ``pad`` is free."""
        b = self.blocked if blocked is None else blocked
        return bool((~b[self.window(rect, pad)]).any())

    def free_near(self, rect: Rect, distance: float, blocked: np.ndarray | None = None) -> bool:
        """Whether a free cell centre lies within Euclidean ``distance`` (m) of ``rect``."""
        b = self.blocked if blocked is None else blocked
        rs, cs = self.window(rect, distance)
        sub = ~b[rs, cs]
        if not sub.any():
            return False
        xs = self.origin[0] + (np.arange(cs.start, cs.stop) + 0.5) * self.cell
        ys = self.origin[1] + (np.arange(rs.start, rs.stop) + 0.5) * self.cell
        dx = np.maximum(np.maximum(rect[0] - xs, xs - rect[2]), 0.0)
        dy = np.maximum(np.maximum(rect[1] - ys, ys - rect[3]), 0.0)
        near = dy[:, None] ** 2 + dx[None, :] ** 2 <= distance**2
        return bool((sub & near).any())


def scene_bounds(scene: Scene, margin: float = 0.1) -> Rect:
    """Rectangle around all rooms and walls, world metres."""
    rects = [r.bounds for r in scene.rooms] + [wall_rect(w) for w in scene.walls]
    if not rects:
        rects = [footprint(o.position, o.yaw, o.size) for o in scene.objects]
    a = np.asarray(rects, dtype=float)
    return (
        a[:, 0].min() - margin,
        a[:, 1].min() - margin,
        a[:, 2].max() + margin,
        a[:, 3].max() + margin,
    )


def free_space_grid(
    scene: Scene, robot_radius: float = 0.18, margin: float = 0.05, cell: float = 0.05
) -> FreeSpaceGrid:
    """Coarse free-space grid of a scene.

    Args:
        scene: the scene; walls and object footprints are obstacles.
        robot_radius: robot radius, metres.
        margin: extra clearance on top of the radius, metres.
        cell: cell side, metres.

    Returns:
        The grid; cells outside the walls' extent are blocked only where an outer wall
        (inflated) covers them, so callers usually restrict to room interiors.
    """
    # No margin: for generated scenes this is exactly the generator's own grid.
    grid = FreeSpaceGrid.empty(scene_bounds(scene, margin=0.0), cell, robot_radius + margin)
    for w in scene.walls:
        grid.add(wall_rect(w))
    for obj in scene.objects:
        for rect in object_obstacles(obj):
            grid.add(rect)
    # Everything outside the rooms is not walkable.
    inside = np.zeros_like(grid.blocked)
    for room in scene.rooms:
        inside[grid.window(room.bounds)] = True
    if scene.rooms:
        for d in scene.doorways:
            half = d.width / 2 + 0.2
            rect = (d.center[0] - half, d.center[1] - half, d.center[0] + half, d.center[1] + half)
            inside[grid.window(rect)] = True
        grid.blocked |= ~inside
    return grid
