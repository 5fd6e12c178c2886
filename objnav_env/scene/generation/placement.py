"""Furniture placement in a floor plan, driven by :data:`objnav_env.scene.generation.priors.ROOM_PRIORS`.

Sizes come from :func:`~objnav_env.scene.furniture.catalog.sample_size`; an item that does
not fit is retried with fresh sizes shrunk by up to ``MIN_SHRINK`` (never below the
variant's size range) and dropped when no pose passes the checks.

Yaws are multiples of 90 degrees (index ``q``: yaw = q * pi/2), except a small
jitter for chairs around tables; every footprint is the axis-aligned bounding box
of the rotated size box (world x/y, metres), so overlap checks stay exact or
conservative. With the furniture convention (front = local +y), ``q`` faces
world direction ``FRONT[q]``; an object with its back to the south wall has q = 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from objnav_env.scene.furniture.catalog import (
    DOOR_JAMB_WIDTH,
    sample_size,
    size_bounds,
    variant_count,
)
from objnav_env.scene.generation.config import GeneratorConfig
from objnav_env.scene.generation.layout import Plan
from objnav_env.scene.generation.priors import (
    MIN_SHRINK,
    OPEN_KITCHEN,
    ROOM_PRIORS,
    Prior,
)
from objnav_env.scene.navigation.freespace import FreeSpaceGrid, Rect, footprint

#: Facing direction (world x, y) of quarter-turn index q.
FRONT: dict[int, tuple[int, int]] = {0: (0, 1), 1: (-1, 0), 2: (0, -1), 3: (1, 0)}
#: Quarter index of an object whose back is against a wall side.
SIDE_Q: dict[str, int] = {"S": 0, "E": 1, "N": 2, "W": 3}
_DIR_SIDE: dict[tuple[int, int], str] = {(0, 1): "N", (-1, 0): "W", (0, -1): "S", (1, 0): "E"}
#: Chairs face their anchor; coffee tables keep the sofa's orientation. (flip, gap range m)
_FRONT_PARAMS: dict[str, tuple[bool, tuple[float, float]]] = {
    "chair": (True, (0.03, 0.18)),
    "table": (False, (0.35, 0.55)),
}
_ANCHOR_REQUIRED = {"around", "front"}
#: Tolerance of the gap checks, metres (positions are rounded to 0.1 mm).
_TOL = 2e-4
#: Yaw of each quarter index, rounded to the 4 decimals the scene files keep.
_QUARTER_YAW: tuple[float, ...] = (0.0, 1.5708, 3.1416, -1.5708)


@dataclass(frozen=True)
class Placement:
    """A placed furniture object (world frame, metres, radians)."""

    category: str
    variant: int
    size: tuple[float, float, float]
    x: float
    y: float
    yaw: float
    q: int
    room: int
    seed: int

    @property
    def rect(self) -> Rect:
        """Footprint: axis-aligned bounding box of the rotated size box."""
        return footprint((self.x, self.y), self.yaw, self.size)


@dataclass
class _Room:
    index: int
    bounds: Rect
    zones: list[Rect]
    placed: list[Placement]


Size3 = tuple[float, float, float]
Candidate = tuple[float, float, int, float]  # x, y, q, yaw jitter
Style = Callable[
    [
        "GeneratorConfig",
        _Room,
        tuple[float, float, float],
        np.random.Generator,
        "Placement | None",
        str,
    ],
    "Candidate | None",
]


def _half(size: tuple[float, float, float], q: int) -> tuple[float, float]:
    return (size[0] / 2, size[1] / 2) if q % 2 == 0 else (size[1] / 2, size[0] / 2)


def _against(
    cfg: GeneratorConfig, b: Rect, side: str, size: tuple[float, float, float], along: float | None
) -> Candidate | None:
    """Back to wall ``side``; ``along`` in [0, 1] picks the position along the wall."""
    q = SIDE_Q[side]
    hx, hy = _half(size, q)
    g = cfg.furniture_gap
    u = 0.5 if along is None else along
    if side in "SN":
        lo, hi = b[0] + g + hx, b[2] - g - hx
        y = b[1] + g + hy if side == "S" else b[3] - g - hy
        return None if lo > hi else (lo + u * (hi - lo), y, q, 0.0)
    lo, hi = b[1] + g + hy, b[3] - g - hy
    x = b[0] + g + hx if side == "W" else b[2] - g - hx
    return None if lo > hi else (x, lo + u * (hi - lo), q, 0.0)


def _random_side(b: Rect, rng: np.random.Generator) -> str:
    w, h = b[2] - b[0], b[3] - b[1]
    p = np.array([w, h, w, h])
    return "SENW"[int(rng.choice(4, p=p / p.sum()))]


def _style_wall(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Back against a random wall (chosen by length), anywhere along it."""
    return _against(cfg, room.bounds, _random_side(room.bounds, rng), size, float(rng.uniform()))


def _style_corner(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Back against a random wall, pushed to one of its ends."""
    return _against(cfg, room.bounds, _random_side(room.bounds, rng), size, float(rng.integers(2)))


def _style_center(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Near the room centre, long side along the room's long side."""
    b = room.bounds
    wide = (b[2] - b[0]) >= (b[3] - b[1])
    q = int(rng.choice((0, 2) if wide == (size[0] >= size[1]) else (1, 3)))
    cx = (b[0] + b[2]) / 2 + rng.uniform(-0.15, 0.15) * (b[2] - b[0])
    cy = (b[1] + b[3]) / 2 + rng.uniform(-0.15, 0.15) * (b[3] - b[1])
    return (cx, cy, q, 0.0)


def _style_around(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Beside one side of the anchor table, in a seat slot, facing the table."""
    assert anchor is not None
    a = anchor.rect
    lens = np.array([a[2] - a[0], a[3] - a[1], a[2] - a[0], a[3] - a[1]])
    side = "SENW"[int(rng.choice(4, p=lens / lens.sum()))]
    q = {"S": 0, "N": 2, "W": 3, "E": 1}[side]
    jitter = float(rng.uniform(-0.12, 0.12))
    r = footprint((0.0, 0.0), q * np.pi / 2 + jitter, size)
    hx, hy = r[2], r[3]
    gap = rng.uniform(0.02, 0.2)
    n_slots = max(int((lens["SENW".index(side)]) // 0.55), 1)
    u = (int(rng.integers(n_slots)) + 0.5) / n_slots
    if side in "SN":
        x = a[0] + u * (a[2] - a[0])
        y = a[1] - gap - hy if side == "S" else a[3] + gap + hy
    else:
        y = a[1] + u * (a[3] - a[1])
        x = a[0] - gap - hx if side == "W" else a[2] + gap + hx
    return (x, y, q, jitter)


def _style_front(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """In front of the anchor: a chair facing a desk, a coffee table before a sofa."""
    assert anchor is not None
    flip, gaps = _FRONT_PARAMS.get(category, (False, (0.3, 0.6)))
    q = (anchor.q + 2) % 4 if flip else anchor.q
    fx, fy = FRONT[anchor.q]
    a = anchor.rect
    ahx, ahy = (a[2] - a[0]) / 2, (a[3] - a[1]) / 2
    hx, hy = _half(size, q)
    d = rng.uniform(*gaps)
    lateral = rng.uniform(-0.2, 0.2)
    if fx == 0:
        return (anchor.x + lateral * ahx, anchor.y + fy * (ahy + d + hy), q, 0.0)
    return (anchor.x + fx * (ahx + d + hx), anchor.y + lateral * ahy, q, 0.0)


def _style_opposite(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Against the wall the anchor faces, roughly in line with it, facing back."""
    assert anchor is not None
    side = _DIR_SIDE[FRONT[anchor.q]]
    b = room.bounds
    c = _against(cfg, b, side, size, 0.5)
    if c is None:
        return None
    jit = rng.uniform(-0.8, 0.8)
    if side in "SN":
        return (anchor.x + jit, c[1], c[2], 0.0)
    return (c[0], anchor.y + jit, c[2], 0.0)


def _style_beside(
    cfg: GeneratorConfig,
    room: _Room,
    size: Size3,
    rng: np.random.Generator,
    anchor: Placement | None,
    category: str,
) -> Candidate | None:
    """Next to the anchor, same orientation, backs aligned on the same wall."""
    assert anchor is not None
    q = anchor.q
    fx, fy = FRONT[q]
    a = anchor.rect
    hx, hy = _half(size, q)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    gap = rng.uniform(0.03, 0.12)
    if fx == 0:  # anchor faces +-y: neighbours along x, backs aligned on the wall side
        back = a[1] if fy > 0 else a[3]
        x = anchor.x + sign * ((a[2] - a[0]) / 2 + gap + hx)
        return (x, back + fy * hy, q, 0.0)
    back = a[0] if fx > 0 else a[2]
    y = anchor.y + sign * ((a[3] - a[1]) / 2 + gap + hy)
    return (back + fx * hx, y, q, 0.0)


STYLES: dict[str, Style] = {
    "wall": _style_wall,
    "corner": _style_corner,
    "center": _style_center,
    "around": _style_around,
    "front": _style_front,
    "opposite": _style_opposite,
    "beside": _style_beside,
}


def _overlaps(a: Rect, b: Rect, gap: float) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


class _Checker:
    """Validity checks of a candidate footprint against the plan and the grid."""

    def __init__(
        self,
        cfg: GeneratorConfig,
        grid: FreeSpaceGrid,
        rooms: list[_Room],
        door_cells: list[tuple[int, int]],
    ):
        self.cfg = cfg
        self.grid = grid
        self.room_windows = [grid.window(r.bounds) for r in rooms]
        self.door_cells = door_cells
        self.placed_rects: list[Rect] = []

    def ok(self, room: _Room, rect: Rect, anchor: Placement | None, hug_anchor: bool) -> bool:
        cfg, b, g = self.cfg, room.bounds, self.cfg.furniture_gap - _TOL
        if rect[0] < b[0] + g or rect[1] < b[1] + g or rect[2] > b[2] - g or rect[3] > b[3] - g:
            return False
        if any(_overlaps(rect, z, 0.0) for z in room.zones):
            return False
        for p in room.placed:
            gap = cfg.tucked_gap if (hug_anchor and p is anchor) else cfg.furniture_gap
            if _overlaps(rect, p.rect, gap - _TOL):
                return False
        blocked = self.grid.with_obstacle(rect)
        if any(blocked[rc] for rc in self.door_cells):
            return False
        if not all((~blocked[w]).any() for w in self.room_windows):
            return False
        if self.grid.labels(blocked)[1] != 1:
            return False
        return all(
            self.grid.free_near(r, cfg.approach_distance, blocked)
            for r in (*self.placed_rects, rect)
        )

    def commit(self, rect: Rect) -> None:
        self.grid.add(rect)
        self.placed_rects.append(rect)


def door_zones(plan: Plan, cfg: GeneratorConfig) -> list[Rect]:
    """Keep-out rectangles around every doorway (both sides of the wall), metres."""
    zones = []
    for d in plan.doors:
        cx, cy = d.center
        along = max(d.width / 2 + DOOR_JAMB_WIDTH + 0.15, cfg.door_clear_radius)
        across = max(cfg.wall_thickness / 2 + cfg.door_clear_depth, cfg.door_clear_radius)
        if d.adj.axis == "x":
            zones.append((cx - along, cy - across, cx + along, cy + across))
        else:
            zones.append((cx - across, cy - along, cx + across, cy + along))
    return zones


def place_furniture(
    plan: Plan,
    rooms_bounds: list[Rect],
    grid: FreeSpaceGrid,
    cfg: GeneratorConfig,
    rng: np.random.Generator,
) -> list[Placement]:
    """Place furniture room by room following the priors table.

    Args:
        plan: the floor plan (room types and doors).
        rooms_bounds: floor rectangle of each room, world metres.
        grid: free-space grid with walls and door jambs already blocked; furniture is
            added to it as it is placed.
        cfg: generator settings.
        rng: random generator (consumed deterministically).

    Returns:
        The placements, in placement order.
    """
    zones = door_zones(plan, cfg)
    rooms = [
        _Room(i, b, [z for z in zones if _overlaps(z, b, 0.0)], [])
        for i, b in enumerate(rooms_bounds)
    ]
    door_cells = [grid.cell_of(*d.center) for d in plan.doors]
    checker = _Checker(cfg, grid, rooms, door_cells)
    has_kitchen = "kitchen" in plan.types
    out: list[Placement] = []
    for room, rtype in zip(rooms, plan.types):
        rows = ROOM_PRIORS[rtype] + (
            OPEN_KITCHEN if rtype == "living_room" and not has_kitchen else ()
        )
        b = room.bounds
        area = (b[2] - b[0]) * (b[3] - b[1])
        for prior in rows:
            if rng.random() >= prior.prob or area < prior.min_area:
                continue
            for _ in range(int(rng.integers(prior.count[0], prior.count[1] + 1))):
                p = _place_one(cfg, room, prior, checker, rng)
                if p is not None:
                    room.placed.append(p)
                    checker.commit(p.rect)
                    out.append(p)
    return out


def _latest(room: _Room, category: str | None) -> Placement | None:
    for p in reversed(room.placed):
        if p.category == category:
            return p
    return None


def _place_one(
    cfg: GeneratorConfig, room: _Room, prior: Prior, checker: _Checker, rng: np.random.Generator
) -> Placement | None:
    anchor = _latest(room, prior.anchor) if prior.anchor else None
    style = prior.style
    if prior.anchor and anchor is None:
        if style in _ANCHOR_REQUIRED:
            return None
        style = "wall"
    variants = prior.variants or tuple(range(variant_count(prior.category)))
    variant = int(variants[int(rng.integers(len(variants)))])
    seed = int(rng.integers(0, 2**31 - 1))
    base = sample_size(prior.category, variant, rng)
    (wmin, _), (dmin, _), _ = size_bounds(prior.category, variant)
    tries = cfg.placement_tries
    for k in range(tries):
        if k and k % 8 == 0:
            base = sample_size(prior.category, variant, rng)
        shrink = 1.0 - (1.0 - MIN_SHRINK) * k / max(tries - 1, 1)
        # Shrink to fit, but never below the category's realistic size range.
        size = (
            round(max(base[0] * shrink, wmin), 3),
            round(max(base[1] * shrink, dmin), 3),
            base[2],
        )
        # Soft-anchored styles give up on their anchor for the last third of the tries.
        kstyle = (
            "wall"
            if (anchor is not None and style not in _ANCHOR_REQUIRED and 3 * k >= 2 * tries)
            else style
        )
        cand = STYLES[kstyle](cfg, room, size, rng, anchor, prior.category)
        if cand is None:
            continue
        x, y, q, jitter = cand
        yaw = _QUARTER_YAW[q]
        if jitter:
            yaw = round(float(np.arctan2(np.sin(yaw + jitter), np.cos(yaw + jitter))), 4)
        p = Placement(
            prior.category,
            variant,
            size,
            round(float(x), 4),
            round(float(y), 4),
            yaw,
            q,
            room.index,
            seed,
        )
        if checker.ok(room, p.rect, anchor, style in _ANCHOR_REQUIRED):
            return p
    return None
