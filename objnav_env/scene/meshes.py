"""World-frame meshes of a scene, rebuilt deterministically from its spec.

Everything that needs geometry (the renderer, the navigation grid, visibility
tests) consumes the same list of :class:`Part` objects, so they always agree.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from objnav_env.scene.furniture.catalog import build_parts
from objnav_env.scene.geometry import Mesh
from objnav_env.scene.io.scenes import load_object_mesh
from objnav_env.scene.spec import Appearance, ObjectSpec, Scene

#: Floors are slabs of this thickness below z = 0, metres.
FLOOR_THICKNESS = 0.05
#: Room floors reach this far under the surrounding walls, metres, so that the
#: floors of two rooms meet inside a doorway.
FLOOR_OVERLAP = 0.1


@dataclass(frozen=True)
class Part:
    """One rigid piece of geometry in the world frame.

    Attributes:
        mesh: triangle mesh, world frame, metres.
        category: category name of what it belongs to.
        instance_id: the object instance it belongs to; 0 for walls and floors
            that are not objects of their own.
        appearance: colour and texture of this piece.
    """

    mesh: Mesh
    category: str
    instance_id: int
    appearance: Appearance


def pose_matrix(position: tuple[float, float, float], yaw: float) -> np.ndarray:
    """Homogeneous 4×4 transform of a rotation about +z by ``yaw`` then a translation."""
    c, s = np.cos(yaw), np.sin(yaw)
    matrix = np.eye(4)
    matrix[:2, :2] = [[c, -s], [s, c]]
    matrix[:3, 3] = position
    return matrix


def _shaded(appearance: Appearance, shade: float) -> Appearance:
    if shade == 1.0:
        return appearance
    color = tuple(float(np.clip(c * shade, 0.0, 1.0)) for c in appearance.color)
    return replace(appearance, color=color)  # type: ignore[arg-type]


def _box(
    extents: tuple[float, float, float], center: tuple[float, float, float], yaw: float = 0.0
) -> Mesh:
    return Mesh.box(extents).transformed(pose_matrix(center, yaw))


def object_parts(scene: Scene, obj: ObjectSpec) -> list[Part]:
    """The world-frame parts of one object instance."""
    transform = pose_matrix(obj.position, obj.yaw)
    if obj.mesh.kind == "procedural":
        pieces = build_parts(obj.category, obj.mesh.variant, obj.size, obj.mesh.seed)
        return [
            Part(
                piece.mesh.transformed(transform),
                obj.category,
                obj.instance_id,
                _shaded(obj.appearance, piece.shade),
            )
            for piece in pieces
        ]
    mesh = Mesh.from_trimesh(load_object_mesh(scene, obj)).transformed(transform)
    return [Part(mesh, obj.category, obj.instance_id, obj.appearance)]


def structure_parts(scene: Scene) -> list[Part]:
    """Floors (one slab per room) and walls (one box per segment)."""
    parts = []
    for room in scene.rooms:
        xmin, ymin = room.bounds[0] - FLOOR_OVERLAP, room.bounds[1] - FLOOR_OVERLAP
        xmax, ymax = room.bounds[2] + FLOOR_OVERLAP, room.bounds[3] + FLOOR_OVERLAP
        mesh = _box(
            (xmax - xmin, ymax - ymin, FLOOR_THICKNESS),
            ((xmin + xmax) / 2, (ymin + ymax) / 2, -FLOOR_THICKNESS / 2),
        )
        parts.append(Part(mesh, "floor", 0, room.floor))
    for wall in scene.walls:
        (x0, y0), (x1, y1) = wall.start, wall.end
        length = float(np.hypot(x1 - x0, y1 - y0))
        if length <= 1e-6:
            continue
        yaw = float(np.arctan2(y1 - y0, x1 - x0))
        mesh = _box(
            (length, wall.thickness, wall.height),
            ((x0 + x1) / 2, (y0 + y1) / 2, wall.height / 2),
            yaw,
        )
        parts.append(Part(mesh, "wall", 0, wall.appearance))
    return parts


def scene_parts(scene: Scene) -> list[Part]:
    """Every part of a scene: structure first, then objects in instance order."""
    parts = structure_parts(scene)
    for obj in scene.objects:
        parts.extend(object_parts(scene, obj))
    return parts
