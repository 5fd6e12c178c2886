"""Procedural low-poly furniture meshes.

Every object is a list of :class:`FurniturePart` meshes in the object's *local
frame*: origin at the centre of the footprint on the bottom face, z up, metres,
x = width, y = depth, z = height. All parts fit inside the size box
``[-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz]``.

Front convention: the side a person approaches (sofa seat, TV screen, toilet
bowl, cabinet doors, bed foot, desk user side) faces local **+y**; the back
(headboard, tank, backrest, faucet, backsplash) is at -y. An object placed with
yaw ``a`` faces world direction ``(-sin a, cos a)``; an object with its back to a
wall therefore faces into the room.

Shapes are built by the sibling modules (``prims``, ``seating``, ``fixtures``, ``decor``) from boxes, cylinders and
low-poly spheres/cones/vessels; this module holds the registry, the size priors
and the public API.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from objnav_env.core.categories import FURNITURE_CATEGORIES
from objnav_env.scene.furniture import decor as dec
from objnav_env.scene.furniture import fixtures as fix
from objnav_env.scene.furniture import seating as sea
from objnav_env.scene.furniture.fixtures import DOOR_HEADER_HEIGHT, DOOR_JAMB_WIDTH
from objnav_env.scene.geometry import Mesh

__all__ = [
    "DOOR_HEADER_HEIGHT",
    "DOOR_JAMB_WIDTH",
    "FurniturePart",
    "PROCEDURAL_CATEGORIES",
    "build_parts",
    "sample_size",
    "size_bounds",
    "variant_count",
]

Size = tuple[float, float, float]
Builder = Callable[[Size, np.random.Generator], list[tuple[Mesh, float]]]
Range = tuple[float, float]


@dataclass(frozen=True)
class FurniturePart:
    """One part of a procedural object.

    Attributes:
        mesh: the part's triangles in the object's local frame (origin at the centre
            of the footprint on the bottom face, z up, metres).
        shade: colour multiplier in (0, 1.5] relative to the instance colour.
    """

    mesh: Mesh
    shade: float


@dataclass(frozen=True)
class _Variant:
    """A shape variant: its builder and its size prior (width, depth, height ranges, m)."""

    build: Builder
    width: Range
    depth: Range
    height: Range
    square: bool = False  # depth is set equal to width (round/square footprints)


_V = _Variant

#: category -> shape variants. Sizes are realistic extents in metres.
_REGISTRY: dict[str, tuple[_Variant, ...]] = {
    "chair": (
        _V(sea.chair_four_leg, (0.42, 0.5), (0.45, 0.55), (0.8, 0.95)),
        _V(sea.chair_stool_back, (0.38, 0.46), (0.38, 0.46), (0.75, 0.95), square=True),
        _V(sea.chair_armchair, (0.65, 0.85), (0.7, 0.85), (0.75, 0.95)),
        _V(sea.chair_office, (0.55, 0.66), (0.55, 0.66), (0.85, 1.05), square=True),
    ),
    "bed": (
        _V(sea.bed_frame, (0.9, 1.8), (1.95, 2.2), (0.8, 1.1)),
        _V(sea.bed_platform, (1.2, 1.8), (1.95, 2.2), (0.55, 0.85)),
        _V(sea.bed_posts, (0.9, 1.6), (1.95, 2.15), (0.8, 1.05)),
    ),
    "plant": (
        _V(dec.plant_ball, (0.35, 0.6), (0.35, 0.6), (0.6, 1.1), square=True),
        _V(dec.plant_conifer, (0.35, 0.6), (0.35, 0.6), (0.9, 1.6), square=True),
        _V(dec.plant_leaves, (0.4, 0.7), (0.4, 0.7), (0.6, 1.2), square=True),
        _V(dec.plant_bush, (0.45, 0.7), (0.45, 0.7), (0.5, 0.9), square=True),
    ),
    "toilet": (
        _V(fix.toilet_tank, (0.36, 0.44), (0.62, 0.72), (0.7, 0.82)),
        _V(fix.toilet_wall_hung, (0.35, 0.42), (0.52, 0.62), (0.75, 0.95)),
        _V(fix.toilet_square, (0.36, 0.44), (0.6, 0.7), (0.72, 0.85)),
    ),
    "tv_monitor": (
        _V(dec.tv_feet, (0.9, 1.5), (0.22, 0.32), (0.6, 0.95)),
        _V(dec.tv_pedestal, (0.8, 1.3), (0.3, 0.42), (0.85, 1.15)),
        _V(dec.tv_monitor_stand, (0.5, 0.72), (0.22, 0.3), (0.85, 1.1)),
        _V(dec.tv_console, (1.0, 1.6), (0.35, 0.45), (0.9, 1.2)),
    ),
    "sofa": (
        _V(sea.sofa_armed, (1.6, 2.4), (0.82, 0.95), (0.75, 0.9)),
        _V(sea.sofa_armless, (1.6, 2.2), (0.78, 0.9), (0.72, 0.85)),
        _V(sea.sofa_sectional, (1.9, 2.4), (1.4, 1.7), (0.75, 0.88)),
    ),
    "table": (
        _V(sea.table_four_leg, (1.0, 1.8), (0.7, 1.0), (0.72, 0.78)),
        _V(sea.table_pedestal, (0.7, 1.1), (0.7, 1.1), (0.72, 0.76), square=True),
        _V(sea.table_trestle, (1.2, 2.0), (0.75, 0.95), (0.72, 0.78)),
        _V(sea.table_coffee, (0.8, 1.3), (0.45, 0.7), (0.38, 0.48)),
    ),
    "cabinet": (
        _V(dec.cabinet_doors, (0.6, 1.4), (0.4, 0.55), (0.75, 1.1)),
        _V(dec.cabinet_drawers, (0.4, 1.1), (0.38, 0.55), (0.55, 1.2)),
        _V(dec.cabinet_wardrobe, (0.9, 1.6), (0.55, 0.65), (1.8, 2.1)),
    ),
    "shelf": (
        _V(dec.shelf_bookcase, (0.6, 1.2), (0.25, 0.38), (1.2, 2.0)),
        _V(dec.shelf_open, (0.6, 1.2), (0.3, 0.45), (1.0, 1.8)),
        _V(dec.shelf_cubes, (0.75, 1.45), (0.3, 0.4), (0.4, 0.85)),
    ),
    "sink": (
        _V(fix.sink_pedestal, (0.45, 0.6), (0.38, 0.5), (0.85, 1.0)),
        _V(fix.sink_vanity, (0.55, 1.0), (0.42, 0.55), (0.95, 1.1)),
        _V(fix.sink_legs, (0.5, 0.7), (0.45, 0.55), (0.9, 1.05)),
    ),
    "bathtub": (
        _V(fix.bathtub_builtin, (1.5, 1.8), (0.7, 0.8), (0.5, 0.6)),
        _V(fix.bathtub_freestanding, (1.45, 1.7), (0.7, 0.8), (0.58, 0.72)),
        _V(fix.bathtub_plinth, (1.55, 1.8), (0.75, 0.85), (0.55, 0.65)),
    ),
    "counter": (
        _V(fix.counter_base, (1.2, 2.4), (0.58, 0.65), (0.88, 0.94)),
        _V(fix.counter_island, (1.0, 1.8), (0.75, 1.0), (0.88, 0.95)),
        _V(fix.counter_backsplash, (1.0, 2.2), (0.6, 0.66), (1.0, 1.15)),
    ),
    "desk": (
        _V(sea.desk_legs, (1.0, 1.6), (0.55, 0.8), (0.72, 0.77)),
        _V(sea.desk_pedestal, (1.1, 1.6), (0.55, 0.75), (0.72, 0.77)),
        _V(sea.desk_panel_riser, (1.0, 1.5), (0.6, 0.8), (0.84, 0.92)),
    ),
    "lamp": (
        _V(dec.lamp_cone, (0.3, 0.45), (0.3, 0.45), (1.35, 1.8), square=True),
        _V(dec.lamp_tripod, (0.4, 0.55), (0.4, 0.55), (1.3, 1.7), square=True),
        _V(dec.lamp_arc, (0.8, 1.2), (0.32, 0.42), (1.6, 2.0)),
    ),
    "door_frame": (
        _V(fix.door_frame_plain, (1.02, 1.22), (0.12, 0.16), (2.05, 2.2)),
        _V(fix.door_frame_trimmed, (1.02, 1.22), (0.12, 0.16), (2.05, 2.2)),
    ),
}

#: Every category :func:`build_parts` understands, furniture first.
PROCEDURAL_CATEGORIES: tuple[str, ...] = (*FURNITURE_CATEGORIES, "door_frame")

assert set(_REGISTRY) == set(PROCEDURAL_CATEGORIES), (
    "furniture registry out of sync with categories"
)


def _variant(category: str, variant: int) -> _Variant:
    try:
        variants = _REGISTRY[category]
    except KeyError:
        raise ValueError(
            f"unknown furniture category {category!r}; known: {', '.join(PROCEDURAL_CATEGORIES)}"
        ) from None
    if (
        isinstance(variant, bool)
        or not isinstance(variant, (int, np.integer))
        or not 0 <= variant < len(variants)
    ):
        raise ValueError(
            f"variant {variant!r} out of range for {category!r}; allowed: 0..{len(variants) - 1}"
        )
    return variants[int(variant)]


def variant_count(category: str) -> int:
    """Number of shape variants of a category.

    Raises:
        ValueError: if the category is unknown (the message lists the known ones).
    """
    _variant(category, 0)
    return len(_REGISTRY[category])


def size_bounds(category: str, variant: int) -> tuple[Range, Range, Range]:
    """The (width, depth, height) ranges, metres, that :func:`sample_size` draws from.

    Raises:
        ValueError: on an unknown category or a variant out of range.
    """
    v = _variant(category, variant)
    return (v.width, v.width if v.square else v.depth, v.height)


def sample_size(category: str, variant: int, rng: np.random.Generator) -> Size:
    """Sample realistic extents (x = width, y = depth, z = height), metres, mm-rounded.

    Raises:
        ValueError: on an unknown category or a variant out of range.
    """
    v = _variant(category, variant)
    w = rng.uniform(*v.width)
    d = w if v.square else rng.uniform(*v.depth)
    h = rng.uniform(*v.height)
    return (round(float(w), 3), round(float(d), 3), round(float(h), 3))


def _build_raw(
    category: str, variant: int, size: tuple[float, float, float], seed: int
) -> list[tuple[Mesh, float]]:
    """Validate the inputs and run the shape builder (unclipped parts, for tests)."""
    v = _variant(category, variant)
    s = tuple(float(x) for x in size)
    if len(s) != 3 or not all(np.isfinite(s)) or min(s) <= 0:
        raise ValueError(f"size must be 3 positive finite numbers (metres), got {size!r}")
    rng = np.random.default_rng(
        [int(seed) & 0xFFFFFFFF, PROCEDURAL_CATEGORIES.index(category), int(variant)]
    )
    return v.build(s, rng)  # type: ignore[arg-type]


def build_parts(
    category: str, variant: int, size: tuple[float, float, float], seed: int
) -> list[FurniturePart]:
    """Build an object's parts in its local frame (see the module docstring).

    Args:
        category: a name from :data:`PROCEDURAL_CATEGORIES`.
        variant: shape variant, ``0 <= variant < variant_count(category)``.
        size: (x, y, z) extents of the object's box, metres, each > 0.
        seed: jitters small details (leg inset, cushion count, leaves); the same
            inputs always give identical vertices.

    Returns:
        Parts whose vertices all lie inside ``[-sx/2, sx/2] x [-sy/2, sy/2] x [0, sz]``.

    Raises:
        ValueError: on an unknown category, a variant out of range or a bad size.
    """
    raw = _build_raw(category, variant, size, seed)
    hi = np.array([size[0] / 2, size[1] / 2, size[2]], dtype=float)
    lo = np.array([-hi[0], -hi[1], 0.0])
    out: list[FurniturePart] = []
    for mesh, shade in raw:
        # Builders place parts inside the box by construction (tested on the raw
        # parts); clipping only removes floating-point overshoot.
        verts = np.clip(np.asarray(mesh.vertices, dtype=float), lo, hi)
        part = Mesh(verts, mesh.faces)
        out.append(FurniturePart(mesh=part, shade=float(np.clip(shade, 0.05, 1.5))))
    return out
