"""Shape builders for plants, lamps, TVs/monitors, shelves and cabinets.

Same conventions as :mod:`objnav_env.scene.furniture.seating`: local frame with
the origin at the centre of the footprint on the bottom face, z up, metres, front
(screen, doors, open side) towards local +y.
"""

from __future__ import annotations

import numpy as np

from objnav_env.scene.furniture.prims import (
    box,
    box_c,
    cone_z,
    cyl_axis,
    cyl_z,
    ellipsoid,
    fill_xy_top,
    fit_group,
    frustum_z,
    legs4,
    rotated_box_z,
    vessel,
)
from objnav_env.scene.geometry import Mesh

Size = tuple[float, float, float]
Parts = list[tuple[Mesh, float]]

POT, FOLIAGE, STEM, SCREEN, BODY, FRAME, ACCENT, SHADE = 0.75, 1.1, 0.5, 0.3, 1.0, 0.8, 0.65, 1.3


# ----------------------------------------------------------------------------- plants
def _pot(
    s: Size, rng: np.random.Generator, frac: tuple[float, float]
) -> tuple[Parts, float, float]:
    """A pot (round or square) and its soil; returns parts, pot height and pot radius."""
    r = min(s[0], s[1]) / 2 * rng.uniform(0.5, 0.7)
    h = s[2] * rng.uniform(*frac)
    if rng.random() < 0.7:
        pot = vessel(0, 0, (r * 0.72, r * 0.72), (r, r), 0.0, h, 0.02, h - 0.04, sections=10)
    else:
        pot = vessel(
            0, 0, (r * 0.85, r * 0.85), (r, r), 0.0, h, 0.02, h - 0.04, sections=8, squareness=0.9
        )
    soil = cyl_z(0, 0, r - 0.025, h - 0.045, h - 0.03, sections=8)
    return [(pot, POT), (soil, STEM)], h, r


def plant_ball(s: Size, rng: np.random.Generator) -> Parts:
    """Pot with a stem and one round foliage ball."""
    parts, h, r = _pot(s, rng, (0.25, 0.4))
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    f0 = h + (sz - h) * rng.uniform(0.05, 0.25)
    rz = (sz - f0) / 2
    parts.append((cyl_z(0, 0, 0.015, h - 0.04, f0 + rz * 0.5, sections=6), STEM))
    parts.append(
        (
            ellipsoid(
                (0, 0, f0 + rz), (hx * rng.uniform(0.85, 1.0), hy * rng.uniform(0.85, 1.0), rz)
            ),
            FOLIAGE,
        )
    )
    return parts


def plant_conifer(s: Size, rng: np.random.Generator) -> Parts:
    """Pot with a trunk and two or three stacked cones (a small conifer)."""
    parts, h, r = _pot(s, rng, (0.15, 0.25))
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    rmax = min(hx, hy)
    n = int(rng.integers(2, 4))
    z0 = h + (sz - h) * rng.uniform(0.05, 0.15)
    parts.append((cyl_z(0, 0, 0.025, h - 0.04, z0 + 0.05, sections=6), STEM))
    span = (sz - z0) / (n * 0.6 + 0.4)
    for k in range(n):
        zb = z0 + k * span * 0.6
        parts.append((cone_z(0, 0, rmax * (1.0 - 0.22 * k), zb, min(zb + span, sz)), FOLIAGE))
    return parts


def plant_leaves(s: Size, rng: np.random.Generator) -> Parts:
    """Pot with several long leaves fanning out (tilted thin boxes)."""
    parts, h, r = _pot(s, rng, (0.25, 0.4))
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    n = int(rng.integers(5, 9))
    leaves: list[Mesh] = []
    for k in range(n):
        yaw = 2 * np.pi * k / n + rng.uniform(-0.3, 0.3)
        tilt = rng.uniform(0.15, 0.6)
        length = (sz - h) * rng.uniform(0.75, 1.05)
        reach = np.sin(tilt) * length / 2
        c = np.array([reach * np.sin(yaw), -reach * np.cos(yaw), h + np.cos(tilt) * length / 2])
        leaves.append(rotated_box_z(c, (rng.uniform(0.06, 0.12), 0.012, length), yaw, tilt))
    leaves = fill_xy_top(
        fit_group(leaves, (-hx, -hy, h - 0.05), (hx, hy, sz)), hx, hy, h - 0.05, sz
    )
    return parts + [(m, FOLIAGE) for m in leaves]


def plant_bush(s: Size, rng: np.random.Generator) -> Parts:
    """Pot with a bushy cluster of three foliage blobs."""
    parts, h, r = _pot(s, rng, (0.3, 0.45))
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    blobs: list[Mesh] = []
    rad = min(hx, hy) * 0.6
    phase = rng.uniform(0, 2 * np.pi)
    for k in range(3):
        a = phase + 2 * np.pi * k / 3
        zc = h + rad * rng.uniform(0.6, 1.4)
        centre = (0.45 * rad * np.cos(a), 0.45 * rad * np.sin(a), zc)
        blobs.append(
            ellipsoid(centre, (rad, rad, rad * rng.uniform(0.8, 1.1)), subdivisions=int(k < 2))
        )
    blobs = fill_xy_top(fit_group(blobs, (-hx, -hy, h - 0.05), (hx, hy, sz)), hx, hy, h - 0.05, sz)
    return parts + [(m, FOLIAGE) for m in blobs]


# ------------------------------------------------------------------------------ lamps
def lamp_cone(s: Size, rng: np.random.Generator) -> Parts:
    """Floor lamp: round base, pole, flared shade."""
    r = min(s[0], s[1]) / 2
    sz = s[2]
    shade_h = rng.uniform(0.22, 0.35)
    return [
        (cyl_z(0, 0, r * rng.uniform(0.5, 0.7), 0.0, 0.03, sections=10), FRAME),
        (cyl_z(0, 0, 0.015, 0.03, sz - shade_h * 0.6, sections=6), FRAME),
        (frustum_z(0, 0, r, r * rng.uniform(0.5, 0.75), sz - shade_h, sz), SHADE),
    ]


def lamp_tripod(s: Size, rng: np.random.Generator) -> Parts:
    """Tripod floor lamp with a drum shade."""
    r = min(s[0], s[1]) / 2
    sz = s[2]
    shade_h = rng.uniform(0.25, 0.35)
    apex = sz - shade_h * 0.5
    leg_r = 0.012
    foot = r - leg_r - 0.005
    parts: Parts = []
    phase = rng.uniform(0, 2 * np.pi)
    for k in range(3):
        a = phase + 2 * np.pi * k / 3
        lift = leg_r * foot / np.hypot(foot, apex) + 1e-4  # the tilted cap rim just clears z = 0
        p0 = (foot * np.cos(a), foot * np.sin(a), lift)
        parts.append((cyl_axis(p0, (0.0, 0.0, apex), leg_r, sections=6), FRAME))
    parts.append((cyl_z(0, 0, r * rng.uniform(0.7, 0.95), sz - shade_h, sz, sections=12), SHADE))
    return parts


def lamp_arc(s: Size, rng: np.random.Generator) -> Parts:
    """Arc lamp: heavy base at -x, pole, horizontal arm and a hanging shade at +x."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    bw = min(0.3, s[0] * 0.4, s[1])
    bx = -hx + bw / 2
    shade_r = min(hy, 0.2)
    sx = hx - shade_r
    top = sz - 0.03
    return [
        (box((-hx, -bw / 2, 0.0), (-hx + bw, bw / 2, 0.05)), ACCENT),
        (cyl_z(bx, 0, 0.02, 0.05, sz, sections=6), FRAME),
        (box((bx, -0.015, top), (sx, 0.015, sz)), FRAME),
        (cyl_z(sx, 0, 0.01, top - 0.15, top, sections=6), FRAME),
        (
            frustum_z(
                sx, 0, shade_r, shade_r * 0.35, top - 0.15 - rng.uniform(0.15, 0.22), top - 0.15
            ),
            SHADE,
        ),
    ]


# --------------------------------------------------------------------------- screens
def _screen(x: float, y_back: float, depth: float, z0: float, z1: float) -> Parts:
    """A screen: a body box with a dark face on its +y side."""
    return [
        (box((-x, y_back, z0), (x, y_back + depth - 0.008, z1)), BODY),
        (
            box(
                (-x + 0.015, y_back + depth - 0.008, z0 + 0.015),
                (x - 0.015, y_back + depth, z1 - 0.015),
            ),
            SCREEN,
        ),
    ]


def tv_feet(s: Size, rng: np.random.Generator) -> Parts:
    """A flat TV standing on two feet directly on the floor."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    bottom = min(rng.uniform(0.06, 0.14), sz * 0.3)
    depth = rng.uniform(0.04, 0.07)
    fx = hx * rng.uniform(0.55, 0.85)
    parts: Parts = []
    for sxn in (-1.0, 1.0):
        parts.append((box((sxn * fx - 0.03, -hy, 0.0), (sxn * fx + 0.03, hy, 0.025)), FRAME))
        parts.append(
            (box((sxn * fx - 0.015, -0.02, 0.025), (sxn * fx + 0.015, 0.02, bottom + 0.05)), FRAME)
        )
    return parts + _screen(hx, -depth / 2, depth, bottom, sz)


def tv_pedestal(s: Size, rng: np.random.Generator) -> Parts:
    """A TV on a central pedestal column with a wide base plate."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    screen_h = min(s[0] * rng.uniform(0.52, 0.6), sz - 0.25)
    bottom = sz - screen_h
    depth = rng.uniform(0.04, 0.07)
    bw = hx * rng.uniform(0.4, 0.7)
    return [
        (box((-bw, -hy, 0.0), (bw, hy, 0.03)), ACCENT),
        (box((-0.04, -0.05, 0.03), (0.04, 0.0, bottom + 0.1)), FRAME),
        *_screen(hx, 0.0, min(depth, hy), bottom, sz),
    ]


def tv_monitor_stand(s: Size, rng: np.random.Generator) -> Parts:
    """A thin monitor on a tall pole stand with a round base."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    r = min(hx, hy)
    screen_h = min(s[0] * rng.uniform(0.55, 0.65), sz - 0.3)
    bottom = sz - screen_h
    return [
        (cyl_z(0, 0, r, 0.0, 0.025, sections=10), ACCENT),
        (cyl_z(0, -r * 0.4, 0.02, 0.025, bottom + screen_h * 0.5, sections=6), FRAME),
        *_screen(hx, -r * 0.4 + 0.02, 0.03, bottom, sz),
    ]


def tv_console(s: Size, rng: np.random.Generator) -> Parts:
    """A TV on a small stand on top of a low media console."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    ch = min(rng.uniform(0.3, 0.48), sz - 0.4)
    tw = hx * rng.uniform(0.75, 0.95)
    parts: Parts = [
        (box((-hx, -hy, 0.05), (hx, hy, ch)), ACCENT),
        (box((-hx + 0.03, -hy + 0.03, 0.0), (hx - 0.03, hy - 0.03, 0.05)), FRAME),
        (box((-0.12, -0.08, ch), (0.12, 0.04, ch + 0.015)), FRAME),
        (box((-0.025, -0.06, ch + 0.015), (0.025, -0.03, ch + 0.08)), FRAME),
    ]
    n = int(rng.integers(2, 4))
    w = (2 * hx - 0.04) / n
    for k in range(n):
        x0 = -hx + 0.02 + k * w
        parts.append((box((x0 + 0.01, hy - 0.004, 0.08), (x0 + w - 0.01, hy, ch - 0.03)), BODY))
    return parts + _screen(tw, -0.03, 0.05, ch + 0.05, sz)


# ---------------------------------------------------------------------------- shelves
def _books(
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    z0: float,
    z_max: float,
    rng: np.random.Generator,
    n: int,
) -> Parts:
    """A row of up to ``n`` upright books standing on a board at z0."""
    parts: Parts = []
    x = x0 + rng.uniform(0.0, 0.1)
    for _ in range(n):
        w = rng.uniform(0.02, 0.06)
        if x + w > x1:
            break
        h = min(rng.uniform(0.15, 0.28), z_max - z0)
        d = (y1 - y0) * rng.uniform(0.6, 0.95)
        parts.append(
            (box((x, y1 - d, z0), (x + w, y1, z0 + h)), float(rng.choice([0.6, 0.9, 1.2])))
        )
        x += w + rng.uniform(0.0, 0.05)
    return parts


def shelf_bookcase(s: Size, rng: np.random.Generator) -> Parts:
    """A closed bookcase: sides, back, top, plinth, boards and some books."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    t = rng.uniform(0.018, 0.03)
    parts: Parts = [
        (box((-hx, -hy, 0.0), (-hx + t, hy, sz)), BODY),
        (box((hx - t, -hy, 0.0), (hx, hy, sz)), BODY),
        (box((-hx + t, -hy, sz - t), (hx - t, hy, sz)), BODY),
        (box((-hx + t, -hy, 0.0), (hx - t, hy - 0.02, 0.08)), FRAME),
        (box((-hx + t, -hy, 0.08), (hx - t, -hy + 0.01, sz - t)), FRAME),
    ]
    n = int(np.clip(round(sz / 0.35), 2, 6))
    pitch = (sz - 0.08 - t) / n
    for k in range(1, n):
        z = 0.08 + k * pitch
        parts.append((box((-hx + t, -hy + 0.01, z - t / 2), (hx - t, hy - 0.005, z + t / 2)), BODY))
    budget = 10
    for k in range(n):
        if budget <= 0 or rng.random() < 0.35:
            continue
        z0 = 0.08 + k * pitch + (t / 2 if k else 0.0)
        row = _books(
            -hx + t,
            hx - t,
            -hy + 0.01,
            hy - 0.01,
            z0,
            0.08 + (k + 1) * pitch - t / 2 - 0.01,
            rng,
            min(budget, 4),
        )
        parts += row
        budget -= len(row)
    return parts


def shelf_open(s: Size, rng: np.random.Generator) -> Parts:
    """An open shelving frame: four posts and several boards, a few items."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    p = rng.uniform(0.025, 0.04)
    parts: Parts = []
    for sxn in (-1.0, 1.0):
        for syn in (-1.0, 1.0):
            x0, x1 = sorted((sxn * hx, sxn * (hx - p)))
            y0, y1 = sorted((syn * hy, syn * (hy - p)))
            parts.append((box((x0, y0, 0.0), (x1, y1, sz)), FRAME))
    n = int(np.clip(round(sz / 0.4), 3, 5))
    for k in range(n):
        z = 0.05 + k * (sz - 0.07) / (n - 1)
        parts.append((box((-hx + p, -hy, z), (hx - p, hy, z + 0.02)), BODY))
        if k < n - 1 and rng.random() < 0.5:
            w, d = rng.uniform(0.1, min(0.3, hx)), rng.uniform(0.1, hy)
            cx = rng.uniform(-hx + p + w / 2, hx - p - w / 2)
            h = min(rng.uniform(0.08, 0.25), (sz - 0.07) / (n - 1) - 0.04)
            parts.append(
                (box_c((cx, 0.0, z + 0.02 + h / 2), (w, d, h)), float(rng.choice([0.6, 1.2])))
            )
    return parts


def shelf_cubes(s: Size, rng: np.random.Generator) -> Parts:
    """A low cube shelf: outer box frame, a grid of dividers, some storage bins."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    t = 0.02
    cols = int(np.clip(round(s[0] / 0.38), 2, 4))
    rows = 2 if sz > 0.55 else 1
    parts: Parts = [
        (box((-hx, -hy, 0.0), (hx, hy, t)), BODY),
        (box((-hx, -hy, sz - t), (hx, hy, sz)), BODY),
        (box((-hx, -hy, t), (-hx + t, hy, sz - t)), BODY),
        (box((hx - t, -hy, t), (hx, hy, sz - t)), BODY),
        (box((-hx + t, -hy, t), (hx - t, -hy + 0.006, sz - t)), FRAME),
    ]
    cw = (2 * hx - t) / cols
    ch = (sz - t) / rows
    for c in range(1, cols):
        x = -hx + c * cw
        parts.append((box((x, -hy, t), (x + t, hy, sz - t)), BODY))
    for r in range(1, rows):
        parts.append((box((-hx + t, -hy, r * ch), (hx - t, hy, r * ch + t)), BODY))
    for c in range(cols):
        for r in range(rows):
            if rng.random() < 0.4:
                x0 = -hx + c * cw + t + 0.01
                z0 = r * ch + t
                parts.append(
                    (
                        box(
                            (x0, -hy + 0.03, z0),
                            (x0 + cw - t - 0.02, hy - 0.01, z0 + (ch - t) * 0.85),
                        ),
                        ACCENT,
                    )
                )
    return parts


# --------------------------------------------------------------------------- cabinets
def _fronts(
    hx: float, hy: float, z0: float, z1: float, cols: int, rows: int, vertical_handles: bool
) -> Parts:
    """Door or drawer fronts on the +y face, each with a small handle."""
    parts: Parts = []
    w = (2 * hx - 0.02) / cols
    h = (z1 - z0) / rows
    for c in range(cols):
        for r in range(rows):
            x0 = -hx + 0.01 + c * w
            zb = z0 + r * h
            parts.append(
                (
                    box(
                        (x0 + 0.004, hy - 0.035, zb + 0.004),
                        (x0 + w - 0.004, hy - 0.015, zb + h - 0.004),
                    ),
                    ACCENT,
                )
            )
            if vertical_handles:
                hxc = x0 + (w - 0.04 if c % 2 == 0 else 0.04)
                hzc = zb + h * 0.5
                parts.append(
                    (box_c((hxc, hy - 0.0075, hzc), (0.015, 0.015, min(0.14, h * 0.4))), 0.5)
                )
            else:
                parts.append(
                    (
                        box_c(
                            (x0 + w / 2, hy - 0.0075, zb + h * 0.75),
                            (min(0.12, w * 0.4), 0.015, 0.015),
                        ),
                        0.5,
                    )
                )
    return parts


def cabinet_doors(s: Size, rng: np.random.Generator) -> Parts:
    """A sideboard with one to three doors, on a plinth or legs."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    base = rng.uniform(0.06, 0.15)
    parts: Parts = [(box((-hx, -hy, base), (hx, hy - 0.035, sz)), BODY)]
    if rng.random() < 0.5:
        parts.append((box((-hx + 0.03, -hy + 0.03, 0.0), (hx - 0.03, hy - 0.06, base)), FRAME))
    else:
        parts += [(m, FRAME) for m in legs4(hx, hy - 0.035, 0.02, 0.04, base)]
    cols = int(np.clip(round(s[0] / 0.45), 1, 3))
    return parts + _fronts(hx, hy, base + 0.01, sz - 0.01, cols, 1, True)


def cabinet_drawers(s: Size, rng: np.random.Generator) -> Parts:
    """A chest of drawers."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    base = rng.uniform(0.04, 0.1)
    rows = int(np.clip(round((sz - base) / 0.2 + rng.uniform(-0.5, 0.5)), 2, 6))
    cols = 2 if s[0] > 0.85 and rng.random() < 0.6 else 1
    parts: Parts = [
        (box((-hx, -hy, base), (hx, hy - 0.035, sz)), BODY),
        (box((-hx + 0.02, -hy + 0.02, 0.0), (hx - 0.02, hy - 0.05, base)), FRAME),
    ]
    return parts + _fronts(hx, hy, base + 0.01, sz - 0.02, cols, rows, False)


def cabinet_wardrobe(s: Size, rng: np.random.Generator) -> Parts:
    """A tall wardrobe with two or three doors, a crown and a plinth."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    parts: Parts = [
        (box((-hx + 0.01, -hy, 0.08), (hx - 0.01, hy - 0.035, sz - 0.05)), BODY),
        (box((-hx + 0.02, -hy + 0.02, 0.0), (hx - 0.02, hy - 0.05, 0.08)), FRAME),
        (box((-hx, -hy, sz - 0.05), (hx, hy, sz)), FRAME),
    ]
    cols = 3 if s[0] > 1.3 and rng.random() < 0.6 else 2
    return parts + _fronts(hx - 0.01, hy, 0.09, sz - 0.06, cols, 1, True)
