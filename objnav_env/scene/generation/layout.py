"""Apartment floor plans: footprint, room partition, room types, doors and walls.

Coordinates are world x/y in metres. The plan is built on wall *centre lines*:
each room is a cell of a binary space partition of the outer rectangle
``[0, W] x [0, H]``; its floor (``Room.bounds``) is the cell shrunk by half a wall
thickness on every side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.scene.furniture.catalog import DOOR_JAMB_WIDTH
from objnav_env.scene.generation.config import GeneratorConfig

Rect = tuple[float, float, float, float]
_EPS = 1e-6


@dataclass(frozen=True)
class Adjacency:
    """Two cells sharing a wall: the wall runs along ``axis`` at ``coord`` from lo to hi."""

    a: int
    b: int
    axis: str  # "x": wall along x (at y = coord); "y": wall along y (at x = coord)
    coord: float
    lo: float
    hi: float


@dataclass(frozen=True)
class Door:
    """A door in a shared wall: clear ``width``, centre ``pos`` along the wall (m)."""

    adj: Adjacency
    pos: float
    width: float

    @property
    def center(self) -> tuple[float, float]:
        """World (x, y) of the opening's centre."""
        return (self.pos, self.adj.coord) if self.adj.axis == "x" else (self.adj.coord, self.pos)

    @property
    def gap(self) -> float:
        """Length of the wall gap: clear width plus both jambs, metres."""
        return self.width + 2 * DOOR_JAMB_WIDTH


@dataclass(frozen=True)
class Plan:
    """A floor plan: cells (centre-line rectangles), room types, doors."""

    width: float
    height: float
    cells: tuple[Rect, ...]
    types: tuple[str, ...]
    doors: tuple[Door, ...]


# ------------------------------------------------------------------------- partition
def _split(cell: Rect, axis: int, at: float) -> tuple[Rect, Rect]:
    x0, y0, x1, y1 = cell
    if axis == 0:
        return (x0, y0, at, y1), (at, y0, x1, y1)
    return (x0, y0, x1, at), (x0, at, x1, y1)


def _aspect(cell: Rect) -> float:
    w, h = cell[2] - cell[0], cell[3] - cell[1]
    return max(w, h) / max(min(w, h), 1e-9)


def _partition(
    cfg: GeneratorConfig, rng: np.random.Generator, area: float, n_rooms: int
) -> tuple[list[Rect], set[int]] | None:
    """Binary space partition of a random rectangle; returns (cells, hallway cell ids)."""
    t = cfg.wall_thickness
    side = cfg.min_room_side + t  # minimal cell side on centre lines
    aspect = rng.uniform(1.0, 1.7)
    fp = area * 1.12
    w, h = np.sqrt(fp * aspect), np.sqrt(fp / aspect)
    if rng.random() < 0.5:
        w, h = h, w
    if min(w, h) < side:
        return None
    cells: list[Rect] = [(0.0, 0.0, float(w), float(h))]
    hallways: set[int] = set()
    hall_w = rng.uniform(*cfg.hallway_width) + t
    short = min(w, h)
    if n_rooms >= 5 and rng.random() < cfg.hallway_prob and short >= 2 * side + hall_w:
        axis = 1 if w >= h else 0  # split across the short side: the strip runs along the long side
        a = rng.uniform(side, short - hall_w - side)
        lower, rest = _split(cells[0], axis, a)
        hall, upper = _split(rest, axis, a + hall_w)
        cells = [lower, hall, upper]
        hallways = {1}
    while len(cells) < n_rooms:
        dims = np.array([[c[2] - c[0], c[3] - c[1]] for c in cells])
        ok = (dims.max(axis=1) >= 2 * side) & np.array(
            [i not in hallways for i in range(len(cells))]
        )
        if not ok.any():
            break
        weight = np.where(ok, (dims[:, 0] * dims[:, 1]) ** 2, 0.0)
        i = int(rng.choice(len(cells), p=weight / weight.sum()))
        dw, dh = dims[i]
        can = [ax for ax, d in ((0, dw), (1, dh)) if d >= 2 * side]
        longer = 0 if dw >= dh else 1
        axis = (
            longer
            if (longer in can and (max(dw, dh) / min(dw, dh) > 1.3 or len(can) == 1))
            else int(rng.choice(can))
        )
        c = cells[i]
        lo_c, length = (c[0], dw) if axis == 0 else (c[1], dh)
        lo, hi = max(side, 0.3 * length), min(length - side, 0.7 * length)
        if lo > hi:
            lo, hi = side, length - side
        # Of a few random cut positions keep the one giving the least elongated children.
        cuts = lo_c + rng.uniform(lo, hi, size=3)
        a, b = min(
            (_split(c, axis, float(x)) for x in cuts),
            key=lambda ab: max(_aspect(ab[0]), _aspect(ab[1])),
        )
        cells[i] = a
        cells.append(b)
    return cells, hallways


def _rescale(cells: list[Rect], t: float, area: float) -> list[Rect]:
    """Scale the plan about the origin so the total floor (inner) area equals ``area``."""
    d = np.array([[c[2] - c[0], c[3] - c[1]] for c in cells])
    qa = float((d[:, 0] * d[:, 1]).sum())
    qb = -t * float(d.sum())
    qc = len(cells) * t * t - area
    s = (-qb + np.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    return [tuple(float(v * s) for v in c) for c in cells]  # type: ignore[misc]


# ---------------------------------------------------------------------- adjacencies
def adjacencies(cells: list[Rect] | tuple[Rect, ...]) -> list[Adjacency]:
    """All pairs of cells that share a stretch of wall (length > 0)."""
    out: list[Adjacency] = []
    for i, a in enumerate(cells):
        for j in range(i + 1, len(cells)):
            b = cells[j]
            for axis, (p, q) in (("y", (0, 2)), ("x", (1, 3))):
                other = (1, 3) if axis == "y" else (0, 2)
                lo, hi = max(a[other[0]], b[other[0]]), min(a[other[1]], b[other[1]])
                if hi - lo <= _EPS:
                    continue
                if abs(a[q] - b[p]) < _EPS:
                    out.append(Adjacency(i, j, axis, a[q], lo, hi))
                elif abs(b[q] - a[p]) < _EPS:
                    out.append(Adjacency(i, j, axis, a[p], lo, hi))
    return out


# ------------------------------------------------------------------------ room types
def _assign_types(
    cfg: GeneratorConfig, cells: list[Rect], hallways: set[int], rng: np.random.Generator
) -> list[str]:
    t = cfg.wall_thickness
    dims = np.array([[c[2] - c[0] - t, c[3] - c[1] - t] for c in cells])
    area = dims[:, 0] * dims[:, 1]
    types: list[str | None] = [("hallway" if i in hallways else None) for i in range(len(cells))]
    essentials = min(len(cells) - len(hallways), 4)
    # At most one hallway per apartment: the central strip, or else the thinnest long room.
    thin = [
        i
        for i in np.argsort(dims.min(axis=1))
        if dims[i].max() / dims[i].min() >= 2.3 and dims[i].min() <= 2.6
    ]
    if thin and not hallways and len(cells) - 1 >= essentials and area[thin[0]] <= 14.0:
        types[thin[0]] = "hallway"

    def free_ids() -> list[int]:
        return [i for i in range(len(cells)) if types[i] is None]

    order = sorted(free_ids(), key=lambda i: -area[i])
    types[order[0]] = "living_room"
    living = order[0]
    if free_ids():
        types[min(free_ids(), key=lambda i: area[i])] = "bathroom"
    if free_ids():
        types[max(free_ids(), key=lambda i: area[i])] = "bedroom"
    if free_ids():
        adj = {x.a if x.b == living else x.b for x in adjacencies(cells) if living in (x.a, x.b)}
        near = [i for i in free_ids() if i in adj] or free_ids()
        types[int(rng.choice(near))] = "kitchen"
    names = [n for n, _ in cfg.extra_room_types]
    w = np.array([v for _, v in cfg.extra_room_types], dtype=float)
    for i in free_ids():
        pick = names[int(rng.choice(len(names), p=w / w.sum()))]
        if (pick == "bathroom" and area[i] > 9.0) or (pick == "hallway" and "hallway" in types):
            pick = "bedroom"
        types[i] = pick
    return [str(x) for x in types]


# ----------------------------------------------------------------------------- doors
def _door_fits(cfg: GeneratorConfig, adj: Adjacency) -> bool:
    margin = cfg.wall_thickness / 2 + cfg.door_corner_margin
    return adj.hi - adj.lo - 2 * margin >= cfg.door_width[1] + 2 * DOOR_JAMB_WIDTH


def _find(parent: list[int], i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _choose_doors(
    cfg: GeneratorConfig, cells: list[Rect], types: list[str], rng: np.random.Generator
) -> list[Door] | None:
    """Spanning tree over door-capable adjacencies (+ maybe one loop); None if impossible."""
    edges = [a for a in adjacencies(cells) if _door_fits(cfg, a)]
    hub = {"hallway": -0.6, "living_room": -0.4}
    weights = []
    for e in edges:
        ta, tb = types[e.a], types[e.b]
        w = rng.uniform(0.0, 1.0) + hub.get(ta, 0.0) + hub.get(tb, 0.0)
        w += 2.0 * (ta == "bathroom") + 2.0 * (tb == "bathroom")  # bathrooms become leaves
        w += 1.0 * (ta == "bathroom" and tb == "bathroom")
        weights.append(w)
    parent = list(range(len(cells)))
    chosen: list[Adjacency] = []
    degree = np.zeros(len(cells), dtype=int)
    order = list(np.argsort(weights, kind="stable"))
    # Kruskal; a bathroom already connected is skipped while other options remain.
    for strict in (True, False):
        for k in order:
            e = edges[k]
            if e in chosen:
                continue
            if strict and any(types[x] == "bathroom" and degree[x] > 0 for x in (e.a, e.b)):
                continue
            ra, rb = _find(parent, e.a), _find(parent, e.b)
            if ra != rb:
                parent[ra] = rb
                chosen.append(e)
                degree[[e.a, e.b]] += 1
    if len({_find(parent, i) for i in range(len(cells))}) > 1:
        return None
    loops = [
        edges[k]
        for k in order
        if edges[k] not in chosen and "bathroom" not in (types[edges[k].a], types[edges[k].b])
    ]
    if loops and rng.random() < cfg.extra_door_prob:
        chosen.append(loops[int(rng.integers(len(loops)))])
    doors = []
    margin = cfg.wall_thickness / 2 + cfg.door_corner_margin
    for e in chosen:
        width = float(rng.uniform(*cfg.door_width))
        half = width / 2 + DOOR_JAMB_WIDTH
        pos = rng.uniform(e.lo + margin + half, e.hi - margin - half)
        doors.append(Door(e, round(float(pos), 4), round(width, 3)))
    return doors


# ------------------------------------------------------------------------------ plan
def _room_count(cfg: GeneratorConfig, area: float, rng: np.random.Generator) -> int:
    span = max(cfg.max_area - cfg.min_area, 1e-9)
    frac = (area - cfg.min_area) / span if cfg.max_area > cfg.min_area else 0.5
    mean = cfg.min_rooms + 0.3 + frac * (cfg.max_rooms - cfg.min_rooms)
    return int(np.clip(round(mean + rng.normal(0.0, 0.6)), cfg.min_rooms, cfg.max_rooms))


def make_plan(cfg: GeneratorConfig, rng: np.random.Generator) -> Plan:
    """Sample a floor plan satisfying ``cfg`` (retries internally, deterministic in rng).

    Raises:
        RuntimeError: if no valid plan is found in ``cfg.max_layout_attempts`` tries.
    """
    t = cfg.wall_thickness
    for _ in range(cfg.max_layout_attempts):
        pad = min(0.05, (cfg.max_area - cfg.min_area) / 2)  # absorbs the coordinate rounding
        area = float(rng.uniform(cfg.min_area + pad, cfg.max_area - pad))
        n_rooms = _room_count(cfg, area, rng)
        part = _partition(cfg, rng, area, n_rooms)
        if part is None or len(part[0]) < cfg.min_rooms:
            continue
        # 0.1 mm rounding: the scene file format keeps 4 decimals, so files round-trip.
        cells = [tuple(round(v, 4) for v in c) for c in _rescale(part[0], t, area)]
        hallways = part[1]
        inner = np.array([[c[2] - c[0] - t, c[3] - c[1] - t] for c in cells])
        need = np.array(
            [
                cfg.hallway_width[0] - 1e-6 if i in hallways else cfg.min_room_side - 1e-6
                for i in range(len(cells))
            ]
        )
        if (inner.min(axis=1) < need).any():
            continue
        types = _assign_types(cfg, cells, hallways, rng)
        doors = _choose_doors(cfg, cells, types, rng)
        if doors is None:
            continue
        w = max(c[2] for c in cells)
        h = max(c[3] for c in cells)
        return Plan(float(w), float(h), tuple(cells), tuple(types), tuple(doors))
    raise RuntimeError(
        f"no valid floor plan after {cfg.max_layout_attempts} attempts; relax the GeneratorConfig"
    )


def room_bounds(cell: Rect, t: float) -> Rect:
    """Floor rectangle of a cell: shrunk by half a wall thickness on each side."""
    return (
        round(cell[0] + t / 2, 4),
        round(cell[1] + t / 2, 4),
        round(cell[2] - t / 2, 4),
        round(cell[3] - t / 2, 4),
    )


def wall_segments(plan: Plan, t: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Centre-line wall segments (start, end): outer walls and interior walls once, with door gaps."""
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for adj in adjacencies(plan.cells):
        lines.setdefault((adj.axis, round(adj.coord, 6)), []).append((adj.lo, adj.hi))
    outer = {
        ("x", 0.0): (-t / 2, plan.width + t / 2),
        ("x", round(plan.height, 6)): (-t / 2, plan.width + t / 2),
        ("y", 0.0): (-t / 2, plan.height + t / 2),
        ("y", round(plan.width, 6)): (-t / 2, plan.height + t / 2),
    }
    for key, span in outer.items():
        lines[key] = [span]
    gaps: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for d in plan.doors:
        gaps.setdefault((d.adj.axis, round(d.adj.coord, 6)), []).append(
            (d.pos - d.gap / 2, d.pos + d.gap / 2)
        )
    out = []
    for (axis, coord), spans in sorted(lines.items()):
        merged: list[list[float]] = []
        for lo, hi in sorted(spans):
            if merged and lo <= merged[-1][1] + _EPS:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        for lo, hi in merged:
            pieces = [(lo, hi)]
            for g0, g1 in sorted(gaps.get((axis, coord), [])):
                nxt = []
                for p0, p1 in pieces:
                    if g1 <= p0 or g0 >= p1:
                        nxt.append((p0, p1))
                        continue
                    nxt += [(a, b) for a, b in ((p0, g0), (g1, p1)) if b - a > 1e-3]
                pieces = nxt
            for p0, p1 in pieces:
                p0, p1 = round(p0, 4), round(p1, 4)
                if axis == "x":
                    out.append(((p0, coord), (p1, coord)))
                else:
                    out.append(((coord, p0), (coord, p1)))
    return out
