"""The scene-file schema as validation tables, one record per spec dataclass.

Each table row is a :class:`~objnav_env.scene.io.validate.Field`; fields that
have a dataclass default may be omitted from a document and take that default.
Cross-field rules of one record are its ``_check_*`` function. Units and frames
are those of :mod:`objnav_env.scene.spec` (metres, radians, world frame z up);
``objnav_env/scene/SCHEMA.md`` documents the same rules for people.
"""

from __future__ import annotations

from typing import Any

from objnav_env.core.categories import CATEGORIES, ROOM_TYPES, VOID
from objnav_env.scene.io.validate import (
    ROOT,
    Field,
    FieldError,
    JsonObject,
    NonFinite,
    array,
    check_header,
    choice,
    dataclass_default,
    header,
    integer,
    join,
    nullable,
    number,
    optional_field,
    record,
    string,
    vector,
)
from objnav_env.scene.spec import (
    TEXTURES,
    Appearance,
    Doorway,
    Lighting,
    MeshRef,
    ObjectSpec,
    Room,
    Wall,
)

_opt = optional_field

# The validation machinery is re-exported so that loaders need one import.
__all__ = [
    "ROOT",
    "Field",
    "FieldError",
    "JsonObject",
    "NonFinite",
    "array",
    "check_header",
    "choice",
    "header",
    "integer",
    "join",
    "nullable",
    "number",
    "record",
    "string",
    "vector",
    "OBJECT_CATEGORIES",
    "MESH_KIND_FIELDS",
    "MESH_KIND_REQUIRED",
    "UP_AXES",
    "DOORWAY_AXES",
    "UNIT",
    "RGB",
    "XY",
    "XYZ",
    "APPEARANCE",
    "MESH",
    "OBJECT",
    "ROOM",
    "WALL",
    "DOORWAY",
    "LIGHTING",
]

#: Categories an object may have (every category but ``void``).
OBJECT_CATEGORIES: tuple[str, ...] = tuple(name for name in CATEGORIES if name != VOID)
#: ``MeshRef.kind`` values, mapped to the MeshRef fields that apply to that kind.
MESH_KIND_FIELDS: dict[str, tuple[str, ...]] = {
    "procedural": ("variant", "seed"),
    "file": ("path", "scale", "up", "node"),
}
#: MeshRef fields a kind cannot do without.
MESH_KIND_REQUIRED: dict[str, tuple[str, ...]] = {"procedural": (), "file": ("path",)}
#: Up axes a mesh file may be authored with.
UP_AXES: tuple[str, ...] = ("z", "y")
DOORWAY_AXES: tuple[str, ...] = ("x", "y")


UNIT = number(low=0.0, high=1.0)
RGB = vector(3, UNIT, "numbers in [0, 1]")
XY = vector(2, number(), "numbers (x, y)")
XYZ = vector(3, number(), "numbers (x, y, z)")

APPEARANCE = record(
    (
        Field("color", RGB),
        _opt(Appearance, "texture", choice(TEXTURES, "texture")),
        _opt(Appearance, "texture_seed", integer()),
        _opt(Appearance, "texture_scale", number(positive=True)),
    ),
    Appearance,
)


def _check_mesh(values: dict[str, Any], where: str) -> None:
    kind = values["kind"]
    for name in MESH_KIND_REQUIRED[kind]:
        if values[name] is None:
            raise FieldError(f"a mesh of kind {kind!r} needs {name!r}", join(where, name))
    for name, value in values.items():
        if (
            name != "kind"
            and name not in MESH_KIND_FIELDS[kind]
            and value != dataclass_default(MeshRef, name)
        ):
            users = [k for k, used in MESH_KIND_FIELDS.items() if name in used]
            raise FieldError(
                f"{name!r} only applies to mesh kind {' or '.join(map(repr, users))}, not {kind!r}; remove it",
                join(where, name),
            )


MESH = record(
    (
        Field("kind", choice(tuple(MESH_KIND_FIELDS), "mesh kind")),
        _opt(MeshRef, "variant", integer(low=0)),
        _opt(MeshRef, "seed", integer()),
        _opt(MeshRef, "path", nullable(string())),
        _opt(MeshRef, "scale", number(positive=True)),
        _opt(MeshRef, "up", choice(UP_AXES, "up axis")),
        _opt(MeshRef, "node", nullable(string())),
    ),
    MeshRef,
    _check_mesh,
)


def _check_object(values: dict[str, Any], where: str) -> None:
    if values["mesh"].kind == "procedural" and min(values["size"]) <= 0:
        raise FieldError(
            f"a procedural object needs 3 positive extents, got {list(values['size'])}",
            join(where, "size"),
        )


OBJECT = record(
    (
        Field("instance_id", integer(low=1)),
        Field("category", choice(OBJECT_CATEGORIES, "category")),
        Field("position", XYZ),
        Field("yaw", number()),
        Field("size", vector(3, number(low=0.0), "numbers >= 0 (x, y, z extents)")),
        Field("mesh", MESH),
        Field("appearance", APPEARANCE),
        _opt(ObjectSpec, "room", nullable(integer(low=0))),
    ),
    ObjectSpec,
    _check_object,
)


def _check_room(values: dict[str, Any], where: str) -> None:
    xmin, ymin, xmax, ymax = values["bounds"]
    if not (xmin < xmax and ymin < ymax):
        raise FieldError(
            f"expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, got {list(values['bounds'])}",
            join(where, "bounds"),
        )


ROOM = record(
    (
        Field("room_type", choice(ROOM_TYPES, "room type")),
        Field("bounds", vector(4, number(), "numbers [xmin, ymin, xmax, ymax]")),
        Field("floor", APPEARANCE),
    ),
    Room,
    _check_room,
)


def _check_wall(values: dict[str, Any], where: str) -> None:
    if values["start"] == values["end"]:
        raise FieldError(
            f"wall has zero length (start == end == {list(values['start'])})", join(where, "end")
        )


WALL = record(
    (
        Field("start", XY),
        Field("end", XY),
        Field("thickness", number(positive=True)),
        Field("height", number(positive=True)),
        Field("appearance", APPEARANCE),
    ),
    Wall,
    _check_wall,
)


def _check_doorway(values: dict[str, Any], where: str) -> None:
    a, b = values["rooms"]
    if a == b:
        raise FieldError(
            f"a doorway connects two different rooms, got [{a}, {b}]", join(where, "rooms")
        )


DOORWAY = record(
    (
        Field("rooms", vector(2, integer(low=0), "room indices")),
        Field("center", XY),
        Field("width", number(positive=True)),
        Field("axis", choice(DOORWAY_AXES, "doorway axis")),
    ),
    Doorway,
    _check_doorway,
)


def _check_lighting(values: dict[str, Any], where: str) -> None:
    if not any(values["direction"]):
        raise FieldError("light direction must not be the zero vector", join(where, "direction"))


LIGHTING = record(
    (
        _opt(Lighting, "direction", XYZ),
        _opt(Lighting, "color", RGB),
        _opt(Lighting, "ambient", UNIT),
        _opt(Lighting, "diffuse", UNIT),
        _opt(Lighting, "specular", UNIT),
    ),
    Lighting,
    _check_lighting,
)
