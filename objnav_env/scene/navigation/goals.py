"""Goal geometry: instance footprints, visibility sample points and view points.

A *view point* of an instance is a navigable position within the success distance
of the instance's footprint from which a camera at mount height has a clear line
of sight to it. Visibility is answered by a ``first_hit`` callable (the
simulator's ray test), so this module stays free of pybullet.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import ndimage

from objnav_env.scene.meshes import Part
from objnav_env.scene.navigation.navgrid import NavGrid, footprint_mask

#: (origins (N, 3), targets (N, 3)) -> (N,) instance id of the first thing hit.
FirstHit = Callable[[np.ndarray, np.ndarray], np.ndarray]

_SAMPLE_POINTS = 48


def parts_by_instance(parts: Sequence[Part]) -> dict[int, list[Part]]:
    """Group object parts by instance id (structure parts with id 0 are skipped)."""
    grouped: dict[int, list[Part]] = {}
    for part in parts:
        if part.instance_id:
            grouped.setdefault(part.instance_id, []).append(part)
    return grouped


def footprint_cells(parts: Sequence[Part], grid: NavGrid) -> np.ndarray:
    """(K, 2) row, col of the grid cells under an instance's parts."""
    triangles = np.concatenate([np.asarray(p.mesh.triangles) for p in parts])
    return np.argwhere(footprint_mask(triangles, grid.origin, grid.cell_size, grid.shape))


def sample_points(parts: Sequence[Part], count: int = _SAMPLE_POINTS) -> np.ndarray:
    """(count, 3) points on an instance to aim visibility rays at, world frame, metres.

    Vertices are pulled 3 cm towards their part's centre so a ray aimed at a corner
    hits the surface instead of grazing past it. Deterministic.
    """
    points = []
    for part in parts:
        vertices = np.asarray(part.mesh.vertices)
        centre = vertices.mean(axis=0)
        direction = centre - vertices
        norm = np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-9)
        points.append(vertices + direction / norm * np.minimum(norm, 0.03))
        points.append(centre[None])
    cloud = np.concatenate(points)
    # Farthest-point subsampling spreads the rays over the whole instance.
    chosen = [int(np.argmax(cloud[:, 2]))]
    distances = np.linalg.norm(cloud - cloud[chosen[0]], axis=1)
    while len(chosen) < min(count, len(cloud)):
        chosen.append(int(np.argmax(distances)))
        distances = np.minimum(distances, np.linalg.norm(cloud - cloud[chosen[-1]], axis=1))
    return cloud[chosen]


def visible_from(
    first_hit: FirstHit, eyes: np.ndarray, targets: np.ndarray, instance_id: int
) -> np.ndarray:
    """For each eye (N, 3), whether a ray to any target point (K, 3) first hits ``instance_id``."""
    eyes = np.asarray(eyes, dtype=np.float64).reshape(-1, 3)
    origins = np.repeat(eyes, len(targets), axis=0)
    ends = np.tile(targets, (len(eyes), 1))
    hits = first_hit(origins, ends).reshape(len(eyes), len(targets))
    return (hits == instance_id).any(axis=1)


def view_points(
    grid: NavGrid,
    footprint: np.ndarray,
    targets: np.ndarray,
    instance_id: int,
    first_hit: FirstHit,
    eye_height: float,
    max_distance: float,
    stride: int = 2,
) -> np.ndarray:
    """View points of one instance, as (M, 2) world x, y in metres.

    Args:
        grid: the navigation grid.
        footprint: (K, 2) cells of the instance (see :func:`footprint_cells`).
        targets: (P, 3) visibility sample points on the instance.
        instance_id: the instance.
        first_hit: ray test of the simulator.
        eye_height: camera height above the floor, metres.
        max_distance: largest horizontal distance to the footprint, metres.
        stride: keep every ``stride``-th cell in each direction (a lattice).
    """
    near = np.zeros(grid.shape, dtype=bool)
    if len(footprint):
        mask = np.ones(grid.shape, dtype=bool)
        mask[footprint[:, 0], footprint[:, 1]] = False
        near = ndimage.distance_transform_edt(mask) * grid.cell_size <= max_distance
    lattice = np.zeros(grid.shape, dtype=bool)
    lattice[::stride, ::stride] = True
    candidates = np.argwhere(near & grid.navigable & lattice)
    if len(candidates) == 0:
        return np.zeros((0, 2))
    xy = grid.cell_to_world(candidates)
    eyes = np.column_stack([xy, np.full(len(xy), eye_height)])
    return xy[visible_from(first_hit, eyes, targets, instance_id)]


def distance_to_footprint(grid: NavGrid, footprint: np.ndarray, xy: Sequence[float]) -> float:
    """Horizontal distance (metres) from world ``xy`` to the nearest footprint cell centre."""
    if len(footprint) == 0:
        return float("inf")
    centres = grid.cell_to_world(footprint)
    return float(np.min(np.hypot(centres[:, 0] - xy[0], centres[:, 1] - xy[1])))
