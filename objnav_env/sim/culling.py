"""Which scene bodies a camera cannot see, so the renderer can skip them.

TinyRenderer rasterises every triangle of every body, including furniture in rooms hidden
behind walls; its cost per frame therefore grows with the apartment. :class:`VisibilityCuller`
finds bodies that provably contribute no pixel to a frame, by two conservative tests:

1. **Frustum**: all eight corners of the body's bounding box lie outside one plane of the
   view frustum (left, right, top, bottom, near or far).
2. **Walls**: the walls are vertical prisms from the floor to at least ``H`` (their lowest
   top), and the camera is below ``H``. A sight line from the camera to a point lower than
   ``H`` that crosses a wall's footprint in the top-down view passes through the wall, so
   a body lower than ``H`` is hidden if, seen from above, every ray from the camera meets a
   wall before it enters the body's footprint box. Per ray angle the distance
   to the first wall edge is ``r(θ)``; between two consecutive *critical angles* (wall
   corners and crossings of wall edges) the first edge stays the same, where ``r`` is
   ``a / cos(θ - φ)``, and so is the distance at which the ray enters the body's box
   (between the box's own corner angles). Two such functions cross at most once on an
   interval shorter than π, so comparing them on both sides of every critical angle
   decides, exactly up to a small safety margin, whether any ray reaches the box first.

Both tests only remove bodies that cannot be seen; a test renders frames with and without
culling and requires them to be identical.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from objnav_env.core.frame import camera_axes
from objnav_env.scene.meshes import Part

#: Safety margin of the wall test, metres (body boxes grow by it; walls must be nearer by it).
MARGIN = 0.02
#: Angle offset either side of a critical angle, radians.
_EPSILON = 1e-6


@dataclass(frozen=True)
class Frustum:
    """A camera's view volume.

    Attributes:
        position: (3,) optical centre, world frame, metres.
        yaw: heading, radians (world frame, counter-clockwise from +x).
        pitch: radians, negative looks down.
        tan_half_h: tan of half the horizontal field of view.
        tan_half_v: tan of half the vertical field of view.
        near: near plane, metres.
        far: far plane, metres.
    """

    position: tuple[float, float, float]
    yaw: float
    pitch: float
    tan_half_h: float
    tan_half_v: float
    near: float
    far: float


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (K, 2) of 2-D points (N, 2) (Andrew's monotone chain)."""
    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) < 3:
        return pts

    def half(sequence: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for p in sequence:
            while len(chain) >= 2 and _cross(chain[-1] - chain[-2], p - chain[-2]) <= 0:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the cross product of 2-D vectors (..., 2) x (..., 2)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _edge_crossings(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(K, 2) points where two edges ``starts[i]``→``ends[i]`` (E, 2) cross inside both."""
    d = ends - starts
    gap = starts[None, :, :] - starts[:, None, :]  # [i, j] = start_j - start_i
    denominator = _cross(d[:, None, :], d[None, :, :])  # d_i x d_j
    with np.errstate(divide="ignore", invalid="ignore"):
        # start_i + t d_i = start_j + s d_j
        t = _cross(gap, d[None, :, :]) / denominator
        s = _cross(gap, d[:, None, :]) / denominator
    hit = (np.abs(denominator) > 1e-12) & (t > 0) & (t < 1) & (s > 0) & (s < 1)
    i, j = np.nonzero(np.triu(hit, 1))
    return starts[i] + t[i, j][:, None] * d[i]


class VisibilityCuller:
    """Decides, per frame, which bodies cannot appear in the image.

    Args:
        body_boxes: (B, 6) world-frame bounding boxes of the bodies, ``(xmin, ymin, zmin,
            xmax, ymax, zmax)``, metres.
        wall_footprints: top-down convex footprints (K_i, 2) of the wall prisms, metres;
            every wall must stand on the floor (z = 0).
        wall_top: the lowest top of any wall, metres.
    """

    def __init__(
        self,
        body_boxes: np.ndarray,
        wall_footprints: list[np.ndarray],
        wall_top: float = 0.0,
    ) -> None:
        self.boxes = np.asarray(body_boxes, dtype=np.float64).reshape(-1, 6)
        self.wall_top = float(wall_top)
        polygons = [np.asarray(f, dtype=np.float64) for f in wall_footprints if len(f) >= 3]
        if polygons:
            self._edge_start = np.concatenate(polygons)
            self._edge_end = np.concatenate([np.roll(p, -1, axis=0) for p in polygons])
            crossings = _edge_crossings(self._edge_start, self._edge_end)
            self._critical = np.concatenate([self._edge_start, crossings])
        else:
            self._edge_start = self._edge_end = self._critical = np.zeros((0, 2))
        # Bodies reaching above the walls are never hidden by them. (Floor slabs reach a
        # little below z = 0, where the walls start, but only their top face at z = 0 can
        # ever be seen.)
        self._occludable = self.boxes[:, 5] <= self.wall_top + 1e-9
        bits = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], dtype=bool)  # (8, 3)
        self._corners = np.where(
            bits[None], self.boxes[:, None, 3:], self.boxes[:, None, :3]
        )  # (B, 8, 3)

    @classmethod
    def for_scene(cls, parts: Sequence[Part], body_boxes: np.ndarray) -> VisibilityCuller:
        """The culler of a scene: its walls (parts of category ``"wall"`` standing on the
        floor) occlude the bodies whose boxes are ``body_boxes``."""
        footprints, tops = [], []
        for part in parts:
            vertices = np.asarray(part.mesh.vertices)
            if part.category != "wall" or vertices[:, 2].min() > 1e-6:
                continue
            footprints.append(convex_hull(vertices[:, :2]))
            tops.append(vertices[:, 2].max())
        return cls(body_boxes, footprints, wall_top=min(tops, default=0.0))

    def hidden(self, frustum: Frustum) -> np.ndarray:
        """(B,) bool: bodies that contribute no pixel to the frame of ``frustum``."""
        hidden = self._outside_frustum(frustum)
        if len(self._edge_start) and frustum.position[2] < self.wall_top - MARGIN:
            candidates = np.flatnonzero(~hidden & self._occludable)
            wedge = _view_wedge(frustum)
            if len(candidates) and wedge is not None:
                hidden[candidates] = self._behind_walls(
                    np.asarray(frustum.position[:2]), candidates, *wedge
                )
        return hidden

    # ------------------------------------------------------------------ tests
    def _outside_frustum(self, f: Frustum) -> np.ndarray:
        right, down, forward = camera_axes(f.yaw, f.pitch)
        corners = self._corners - np.asarray(f.position)
        x, y, z = corners @ right, corners @ down, corners @ forward
        return (
            (z < f.near).all(1)
            | (z > f.far).all(1)
            | (x > f.tan_half_h * z).all(1)
            | (x < -f.tan_half_h * z).all(1)
            | (y > f.tan_half_v * z).all(1)
            | (y < -f.tan_half_v * z).all(1)
        )

    def _behind_walls(
        self, camera: np.ndarray, bodies: np.ndarray, heading: float, low: float, high: float
    ) -> np.ndarray:
        """Which ``bodies`` no ray of the view wedge (``heading`` + [``low``, ``high``] rad, top
        view) reaches before a wall."""
        lo = self.boxes[bodies, :2] - MARGIN
        hi = self.boxes[bodies, 3:5] + MARGIN
        inside = np.all((camera >= lo) & (camera <= hi), axis=1)
        # Angles relative to the heading; each box spans less than π seen from outside it.
        centre = _wrap(np.arctan2(*((lo + hi) / 2 - camera)[:, ::-1].T) - heading)
        corners = (
            np.stack([lo, np.c_[hi[:, 0], lo[:, 1]], hi, np.c_[lo[:, 0], hi[:, 1]]], axis=1)
            - camera
        )
        corner = centre[:, None] + _wrap(
            np.arctan2(corners[..., 1], corners[..., 0]) - heading - centre[:, None]
        )
        # The box's interval, shifted by whole turns so that its middle lies in [-π, π], where
        # the wedge is (the centre alone can be behind the camera while one end is in view).
        middle = (corner.min(axis=1) + corner.max(axis=1)) / 2
        corner -= (2 * np.pi * np.round(middle / (2 * np.pi)))[:, None]
        start = np.maximum(corner.min(axis=1), low)  # the box's interval clipped to the wedge
        stop = np.minimum(corner.max(axis=1), high)
        open_ = stop > start
        # Between two consecutive critical angles (the walls', the box's own corners, where
        # the edge a ray enters the box by changes, and the wedge's ends) both the
        # first-wall distance and the box-entry distance are a / cos(θ - φ); their
        # difference changes sign at most once there, so comparing them on both sides of
        # every critical angle decides the whole interval.
        critical = self._critical - camera
        critical = _wrap(np.arctan2(critical[:, 1], critical[:, 0]) - heading)
        critical = critical[(critical > low) & (critical < high)]
        within = (critical[None, :] > start[:, None]) & (
            critical[None, :] < stop[:, None]
        )  # (B, K)
        used = within.any(axis=0)
        critical, within = critical[used], within[:, used]
        shared = np.concatenate([critical - _EPSILON, critical + _EPSILON])  # (S,)
        own = np.concatenate(
            [
                corner - _EPSILON,
                corner + _EPSILON,
                (start + _EPSILON)[:, None],
                (stop - _EPSILON)[:, None],
            ],
            axis=1,
        )
        own_mask = (own >= start[:, None]) & (own <= stop[:, None])  # (B, 10)
        edges = self._edges_in_wedge(camera, heading, low, high)
        reach = self._first_wall_distance(
            camera, heading + np.concatenate([shared, own.ravel()]), edges
        )
        own_reach = reach[len(shared) :].reshape(own.shape)
        seen = (_seen(camera, lo, hi, heading + own, own_reach) & own_mask).any(axis=1)
        if len(critical):
            angles = np.broadcast_to(heading + shared, (len(bodies), len(shared)))
            shared_reach = np.broadcast_to(reach[: len(shared)], angles.shape)
            seen |= (
                _seen(camera, lo, hi, angles, shared_reach)
                & np.concatenate([within, within], axis=1)
            ).any(axis=1)
        return ~inside & (~open_ | ~seen)

    def _edges_in_wedge(
        self, camera: np.ndarray, heading: float, low: float, high: float
    ) -> np.ndarray:
        """Indices of the wall edges a ray of the wedge can meet: an end inside it, or
        crossing one of its two boundary rays."""
        ends = np.stack([self._edge_start, self._edge_end]) - camera  # (2, E, 2)
        azimuth = _wrap(np.arctan2(ends[..., 1], ends[..., 0]) - heading)
        inside = ((azimuth > low) & (azimuth < high)).any(axis=0)
        crossing = np.isfinite(
            self._wall_distances(camera, heading + np.array([low, high]), None)
        ).any(axis=0)
        return np.flatnonzero(inside | crossing)

    def _first_wall_distance(
        self, camera: np.ndarray, angles: np.ndarray, edges: np.ndarray
    ) -> np.ndarray:
        """(A,) distance from ``camera`` along each ray angle to the first of the wall
        ``edges`` (indices), inf if none."""
        distance = self._wall_distances(camera, angles, edges)
        return distance.min(axis=1) if distance.shape[1] else np.full(len(angles), np.inf)

    def _wall_distances(
        self, camera: np.ndarray, angles: np.ndarray, edges: np.ndarray | None
    ) -> np.ndarray:
        """(A, E) distance from ``camera`` along each ray angle to each wall edge of ``edges``
        (indices; None: all), inf where the ray misses it."""
        direction = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # (A, 2)
        starts, ends = (
            (self._edge_start, self._edge_end)
            if edges is None
            else (self._edge_start[edges], self._edge_end[edges])
        )
        edge = ends - starts  # (E, 2)
        offset = starts - camera  # (E, 2)
        denominator = _cross(direction[:, None, :], edge[None, :, :])  # (A, E)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _cross(offset[None, :, :], edge[None, :, :]) / denominator  # along the ray
            s = _cross(offset[None, :, :], direction[:, None, :]) / denominator  # along the edge
        hit = (np.abs(denominator) > 1e-12) & (t > 0) & (s >= 0) & (s <= 1)
        return np.where(hit, t, np.inf)


def _seen(
    camera: np.ndarray, lo: np.ndarray, hi: np.ndarray, angles: np.ndarray, reach: np.ndarray
) -> np.ndarray:
    """(B, A) bool: the ray from ``camera`` at ``angles[b, a]`` enters box ``b`` (``lo[b]``..
    ``hi[b]``, (B, 2)) before it meets a wall (``reach[b, a]`` away), with the safety margin."""
    dx, dy = np.cos(angles), np.sin(angles)
    # Slab method; an axis-parallel ray gets a tiny component instead of a division by zero.
    dx = np.where(np.abs(dx) < 1e-12, 1e-12, dx)
    dy = np.where(np.abs(dy) < 1e-12, 1e-12, dy)
    x0, x1 = (lo[:, :1] - camera[0]) / dx, (hi[:, :1] - camera[0]) / dx
    y0, y1 = (lo[:, 1:] - camera[1]) / dy, (hi[:, 1:] - camera[1]) / dy
    enter = np.maximum(np.maximum(np.minimum(x0, x1), np.minimum(y0, y1)), 0.0)
    leave = np.minimum(np.maximum(x0, x1), np.maximum(y0, y1))
    return (leave >= enter) & (reach + MARGIN >= enter)


def _view_wedge(f: Frustum) -> tuple[float, float, float] | None:
    """The top view of the frustum: (heading, low, high), the rays' azimuths relative to the
    heading in [low, high] radians; None when the cone reaches straight up or down (then
    every azimuth is in view). The top view of a convex cone is spanned by its edge rays."""
    right, down, forward = (axis[:2] for axis in camera_axes(f.yaw, f.pitch))
    heading_axis = np.array([np.cos(f.yaw), np.sin(f.yaw)])
    left_axis = np.array([-heading_axis[1], heading_axis[0]])
    offsets = []
    for x in (-f.tan_half_h, f.tan_half_h):
        for y in (-f.tan_half_v, f.tan_half_v):
            ray = x * right + y * down + forward
            ahead = ray @ heading_axis
            if ahead <= 1e-6:
                return None
            offsets.append(np.arctan2(ray @ left_axis, ahead))
    return float(f.yaw), min(offsets) - 1e-3, max(offsets) + 1e-3


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi
