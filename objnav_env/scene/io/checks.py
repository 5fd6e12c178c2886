"""Whole-scene consistency checks run after a document has been parsed.

Each check is a function ``(scene, ctx) -> None`` that raises
:class:`~objnav_env.scene.io.schema.FieldError`; :data:`SCENE_CHECKS` lists
them in the order they run (cheap references first, geometry last).

Geometry is tested in the world frame (metres, z up) on boxes: an object is the
box of extents ``size`` whose bottom face is centred at ``position`` and which is
turned by ``yaw`` about +z; a wall is the box along its centre line of width
``thickness`` from z = 0 to ``height``. Structure objects (wall, floor,
door_frame) are exempt from the placement checks.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from objnav_env.core.categories import STRUCTURE_CATEGORIES
from objnav_env.scene.io.validate import FieldError, join
from objnav_env.scene.spec import ObjectSpec, Scene

#: How far (metres) a footprint may poke out of the apartment's floor.
INSIDE_TOLERANCE = 0.05
#: How deep (metres) two furniture boxes, or furniture and a wall, may interpenetrate.
OVERLAP_TOLERANCE = 0.02
#: Spacing (metres) of the points sampled on a footprint for the inside test.
_SAMPLE_SPACING = 0.2


@dataclass(frozen=True)
class CheckContext:
    """Where a scene came from, for resolving files and naming fields.

    Attributes:
        base_dir: folder that relative mesh paths are resolved against.
        objects_field: JSON path of the object list in the source document
            ("objects" for scene files, "meshes" for mesh manifests).
        object_fields: per-object JSON path overriding ``objects_field[i]`` (e.g.
            node names of a single glb scene).
    """

    base_dir: Path
    objects_field: str = "objects"
    object_fields: tuple[str, ...] = field(default=())

    def obj(self, index: int) -> str:
        """JSON path of object ``index``."""
        if self.object_fields:
            return self.object_fields[index]
        return join(self.objects_field, index)


@dataclass(frozen=True)
class Box2D:
    """A rectangle turned by ``yaw``: centre (cx, cy), half extents (hx, hy), metres."""

    cx: float
    cy: float
    hx: float
    hy: float
    yaw: float = 0.0

    def axes(self) -> tuple[tuple[float, float], tuple[float, float]]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c, s), (-s, c)

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies inside the rectangle grown by ``margin``."""
        (ux, uy), (vx, vy) = self.axes()
        dx, dy = x - self.cx, y - self.cy
        return (
            abs(dx * ux + dy * uy) <= self.hx + margin
            and abs(dx * vx + dy * vy) <= self.hy + margin
        )

    def samples(self, inset: float) -> list[tuple[float, float]]:
        """A grid of points covering the rectangle shrunk by ``inset`` (corners included)."""
        (ux, uy), (vx, vy) = self.axes()
        ax, ay = max(self.hx - inset, 0.0), max(self.hy - inset, 0.0)
        nx, ny = 1 + math.ceil(2 * ax / _SAMPLE_SPACING), 1 + math.ceil(2 * ay / _SAMPLE_SPACING)
        points = []
        for i in range(nx):
            a = -ax + 2 * ax * i / max(nx - 1, 1)
            for j in range(ny):
                b = -ay + 2 * ay * j / max(ny - 1, 1)
                points.append((self.cx + a * ux + b * vx, self.cy + a * uy + b * vy))
        return points


def penetration(a: Box2D, b: Box2D) -> float:
    """Depth (metres) by which two rectangles overlap; <= 0 when they are apart.

    Separating-axis test: the smallest overlap of the projections on the four
    edge normals.
    """
    dx, dy = b.cx - a.cx, b.cy - a.cy
    depth = math.inf
    a_axes, b_axes = a.axes(), b.axes()
    for nx, ny in (*a_axes, *b_axes):
        ra = a.hx * abs(a_axes[0][0] * nx + a_axes[0][1] * ny) + a.hy * abs(
            a_axes[1][0] * nx + a_axes[1][1] * ny
        )
        rb = b.hx * abs(b_axes[0][0] * nx + b_axes[0][1] * ny) + b.hy * abs(
            b_axes[1][0] * nx + b_axes[1][1] * ny
        )
        depth = min(depth, ra + rb - abs(dx * nx + dy * ny))
    return depth


def footprint(obj: ObjectSpec) -> Box2D:
    """The object's footprint rectangle in the world frame."""
    return Box2D(obj.position[0], obj.position[1], obj.size[0] / 2, obj.size[1] / 2, obj.yaw)


def _z_overlap(lo_a: float, hi_a: float, lo_b: float, hi_b: float) -> float:
    return min(hi_a, hi_b) - max(lo_a, lo_b)


def _is_structure(obj: ObjectSpec) -> bool:
    return obj.category in STRUCTURE_CATEGORIES


def _label(obj: ObjectSpec) -> str:
    return f"{obj.category} (instance {obj.instance_id})"


# --------------------------------------------------------------------------- checks
def check_not_empty(scene: Scene, ctx: CheckContext) -> None:
    """A scene needs objects and a walkable floor (rooms or floor objects)."""
    if not scene.objects:
        raise FieldError(
            "the scene has no objects; an ObjectNav scene needs at least one", ctx.objects_field
        )
    if not scene.rooms and not scene.objects_of("floor"):
        raise FieldError(
            "the scene has no rooms and no 'floor' objects, so nothing is walkable; add rooms or a floor object",
            "rooms",
        )


def check_instance_ids(scene: Scene, ctx: CheckContext) -> None:
    """Instance ids are unique (they are segmentation ids)."""
    seen: dict[int, int] = {}
    for i, obj in enumerate(scene.objects):
        if obj.instance_id in seen:
            raise FieldError(
                f"instance id {obj.instance_id} is already used by {ctx.obj(seen[obj.instance_id])}; ids must be unique",
                join(ctx.obj(i), "instance_id"),
            )
        seen[obj.instance_id] = i


def check_room_refs(scene: Scene, ctx: CheckContext) -> None:
    """Object and doorway room indices point into ``rooms``."""
    count = len(scene.rooms)
    for i, obj in enumerate(scene.objects):
        if obj.room is not None and obj.room >= count:
            raise FieldError(
                f"room index {obj.room} is out of range; the scene has {count} room(s)",
                join(ctx.obj(i), "room"),
            )
    for i, door in enumerate(scene.doorways):
        for k, room in enumerate(door.rooms):
            if room >= count:
                raise FieldError(
                    f"room index {room} is out of range; the scene has {count} room(s)",
                    join(join(join("doorways", i), "rooms"), k),
                )


def check_mesh_files(scene: Scene, ctx: CheckContext) -> None:
    """Every file-backed object's mesh file exists (relative to ``ctx.base_dir``)."""
    for i, obj in enumerate(scene.objects):
        if obj.mesh.kind == "file" and obj.mesh.path is not None:
            resolved = Path(
                os.path.normpath(ctx.base_dir / obj.mesh.path)
            )  # lexical: base may not exist yet
            if not resolved.is_file():
                raise FieldError(
                    f"mesh file {obj.mesh.path!r} not found (looked for {resolved}); paths are relative to the "
                    "scene file's folder",
                    join(join(ctx.obj(i), "mesh"), "path"),
                )


def check_inside(scene: Scene, ctx: CheckContext) -> None:
    """Non-structure footprints lie within the rooms and floor objects (± tolerance)."""
    areas = [
        Box2D(
            (r.bounds[0] + r.bounds[2]) / 2,
            (r.bounds[1] + r.bounds[3]) / 2,
            (r.bounds[2] - r.bounds[0]) / 2,
            (r.bounds[3] - r.bounds[1]) / 2,
        )
        for r in scene.rooms
    ] + [footprint(obj) for obj in scene.objects_of("floor")]
    for i, obj in enumerate(scene.objects):
        if _is_structure(obj):
            continue
        for x, y in footprint(obj).samples(INSIDE_TOLERANCE):
            if not any(area.contains(x, y, 1e-6) for area in areas):
                raise FieldError(
                    f"{_label(obj)} reaches outside the apartment at ({x:.2f}, {y:.2f}) m (its footprint, size "
                    f"{list(obj.size)} turned by yaw {obj.yaw:.3f}, must lie within the rooms/floor up to "
                    f"{INSIDE_TOLERANCE} m); move it or shrink it",
                    join(ctx.obj(i), "position"),
                )


def _placed(scene: Scene) -> list[tuple[int, ObjectSpec, Box2D]]:
    """Procedural furniture: real mesh files legitimately nest (a chair under a table)."""
    return [
        (i, obj, footprint(obj))
        for i, obj in enumerate(scene.objects)
        if not _is_structure(obj) and obj.mesh.kind == "procedural"
    ]


def check_furniture_overlaps(scene: Scene, ctx: CheckContext) -> None:
    """Procedural furniture boxes do not interpenetrate by more than the tolerance."""
    placed = _placed(scene)
    for k, (i, a, box_a) in enumerate(placed):
        for j, b, box_b in placed[k + 1 :]:
            dz = _z_overlap(
                a.position[2], a.position[2] + a.size[2], b.position[2], b.position[2] + b.size[2]
            )
            reach = math.hypot(box_a.hx, box_a.hy) + math.hypot(box_b.hx, box_b.hy)
            if (
                dz <= OVERLAP_TOLERANCE
                or math.hypot(box_a.cx - box_b.cx, box_a.cy - box_b.cy) >= reach
            ):
                continue
            depth = penetration(box_a, box_b)
            if depth > OVERLAP_TOLERANCE:
                raise FieldError(
                    f"{_label(b)} overlaps {_label(a)} ({ctx.obj(i)}) by {depth:.3f} m (more than "
                    f"{OVERLAP_TOLERANCE} m); move one of them",
                    ctx.obj(j),
                )


def check_wall_overlaps(scene: Scene, ctx: CheckContext) -> None:
    """Procedural furniture does not stand inside a wall segment."""
    placed = _placed(scene)
    for w, wall in enumerate(scene.walls):
        (x0, y0), (x1, y1) = wall.start, wall.end
        box = Box2D(
            (x0 + x1) / 2,
            (y0 + y1) / 2,
            math.hypot(x1 - x0, y1 - y0) / 2,
            wall.thickness / 2,
            math.atan2(y1 - y0, x1 - x0),
        )
        for i, obj, obj_box in placed:
            if (
                _z_overlap(obj.position[2], obj.position[2] + obj.size[2], 0.0, wall.height)
                <= OVERLAP_TOLERANCE
            ):
                continue
            depth = penetration(box, obj_box)
            if depth > OVERLAP_TOLERANCE:
                raise FieldError(
                    f"{_label(obj)} sticks {depth:.3f} m into walls[{w}] (more than {OVERLAP_TOLERANCE} m); "
                    "move it away from the wall",
                    ctx.obj(i),
                )


SceneCheck = Callable[[Scene, CheckContext], None]

#: Every whole-scene check, in the order they run.
SCENE_CHECKS: tuple[SceneCheck, ...] = (
    check_not_empty,
    check_instance_ids,
    check_room_refs,
    check_mesh_files,
    check_inside,
    check_furniture_overlaps,
    check_wall_overlaps,
)


def run_checks(
    scene: Scene, ctx: CheckContext, checks: tuple[SceneCheck, ...] = SCENE_CHECKS
) -> None:
    """Run ``checks`` in order; the first failure raises :class:`FieldError`."""
    for check in checks:
        check(scene, ctx)
