"""Shape builders for toilets, sinks, bathtubs, counters and door frames.

Same conventions as :mod:`objnav_env.scene.furniture.seating`: local frame with
the origin at the centre of the footprint on the bottom face, z up, metres, front
(bowl, basin, open side) towards local +y. Wall-side parts (tanks, backsplashes,
faucets) sit at -y.
"""

from __future__ import annotations

import numpy as np

from objnav_env.scene.furniture.prims import (
    box,
    box_c,
    cyl_z,
    legs4,
    oval_frustum,
    vessel,
)
from objnav_env.scene.geometry import Mesh

Size = tuple[float, float, float]
Parts = list[tuple[Mesh, float]]

CERAMIC, BODY, FRAME, DARK, METAL = 1.1, 1.0, 0.8, 0.6, 0.5

#: Width of each door-frame jamb along the wall, metres. A frame of size x ``w``
#: leaves a clear opening of ``w - 2 * DOOR_JAMB_WIDTH``.
DOOR_JAMB_WIDTH = 0.06
#: Height of the door-frame header (lintel), metres.
DOOR_HEADER_HEIGHT = 0.08


def _faucet(x: float, y_back: float, z0: float, z_top: float, reach: float) -> Parts:
    """A faucet: a vertical post at the back and a spout pointing to +y."""
    return [
        (cyl_z(x, y_back + 0.02, 0.015, z0, z_top, sections=6), METAL),
        (
            box(
                (x - 0.012, y_back + 0.02, z_top - 0.025), (x + 0.012, y_back + 0.02 + reach, z_top)
            ),
            METAL,
        ),
    ]


# ---------------------------------------------------------------------------- toilets
def toilet_tank(s: Size, rng: np.random.Generator) -> Parts:
    """Floor-standing toilet: pedestal, oval bowl, seat, lid up against a tank at -y."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    tank_d = rng.uniform(0.16, 0.22)
    bowl_h = rng.uniform(0.36, 0.42)
    ry = (s[1] - tank_d) / 2 - 0.01
    cy = -hy + tank_d + ry - 0.04
    rx = hx * rng.uniform(0.85, 0.95)
    parts: Parts = [
        (
            oval_frustum(
                0, cy - 0.03, (rx * 0.55, ry * 0.6), (rx * 0.7, ry * 0.75), 0.0, bowl_h * 0.55
            ),
            CERAMIC,
        ),
        (
            vessel(
                0, cy, (rx * 0.7, ry * 0.75), (rx, ry), bowl_h * 0.55, bowl_h, 0.04, bowl_h * 0.6
            ),
            CERAMIC,
        ),
        (vessel(0, cy, (rx, ry), (rx, ry), bowl_h, bowl_h + 0.025, 0.06, bowl_h + 0.01), DARK),
        (box((-hx, -hy, bowl_h - 0.05), (hx, -hy + tank_d, sz - 0.03)), CERAMIC),
        (box((-hx, -hy, sz - 0.03), (hx, -hy + tank_d, sz)), BODY),
        (box((-hx * 0.5, -hy + 0.02, 0.0), (hx * 0.5, -hy + tank_d, bowl_h - 0.05)), CERAMIC),
    ]
    return parts


def toilet_wall_hung(s: Size, rng: np.random.Generator) -> Parts:
    """Wall-hung toilet: a tall flush panel at -y and a floating bowl."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    panel_d = rng.uniform(0.1, 0.15)
    bowl_h = rng.uniform(0.38, 0.43)
    ry = (s[1] - panel_d) / 2
    cy = -hy + panel_d + ry
    rx = hx * rng.uniform(0.8, 0.95)
    return [
        (box((-hx, -hy, 0.0), (hx, -hy + panel_d, sz)), BODY),
        (box_c((0.0, -hy + panel_d + 0.005, sz - 0.2), (0.18, 0.01, 0.12)), METAL),
        (
            vessel(
                0,
                cy,
                (rx * 0.6, ry * 0.7),
                (rx, ry),
                bowl_h - 0.26,
                bowl_h,
                0.04,
                bowl_h - 0.15,
                squareness=0.3,
            ),
            CERAMIC,
        ),
        (
            vessel(
                0,
                cy,
                (rx, ry),
                (rx, ry),
                bowl_h,
                bowl_h + 0.02,
                0.06,
                bowl_h + 0.008,
                squareness=0.3,
            ),
            DARK,
        ),
    ]


def toilet_square(s: Size, rng: np.random.Generator) -> Parts:
    """Boxy modern toilet: block pedestal, squarish bowl, tall slim tank."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    tank_d = rng.uniform(0.15, 0.2)
    bowl_h = rng.uniform(0.38, 0.44)
    ry = (s[1] - tank_d) / 2
    cy = -hy + tank_d + ry
    return [
        (box((-hx * 0.6, -hy + 0.03, 0.0), (hx * 0.6, hy - 0.1, bowl_h * 0.6)), CERAMIC),
        (
            vessel(
                0,
                cy,
                (hx * 0.85, ry * 0.85),
                (hx, ry),
                bowl_h * 0.6,
                bowl_h,
                0.04,
                bowl_h * 0.7,
                squareness=0.8,
            ),
            CERAMIC,
        ),
        (
            vessel(
                0,
                cy,
                (hx, ry),
                (hx, ry),
                bowl_h,
                bowl_h + 0.02,
                0.05,
                bowl_h + 0.008,
                squareness=0.8,
            ),
            DARK,
        ),
        (box((-hx * 0.9, -hy, bowl_h * 0.6), (hx * 0.9, -hy + tank_d, sz)), CERAMIC),
        (box_c((0.0, -hy + tank_d / 2, sz - 0.004), (0.05, 0.05, 0.008)), METAL),
    ]


# ------------------------------------------------------------------------------ sinks
def sink_pedestal(s: Size, rng: np.random.Generator) -> Parts:
    """Pedestal washbasin with a faucet at the back."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    rim = sz - rng.uniform(0.1, 0.16)
    col_r = min(hx, hy) * rng.uniform(0.3, 0.45)
    return [
        (
            oval_frustum(0, -hy * 0.3, (col_r, col_r), (col_r * 0.7, col_r * 0.7), 0.0, rim - 0.12),
            CERAMIC,
        ),
        (
            vessel(
                0,
                0,
                (hx * 0.6, hy * 0.6),
                (hx, hy),
                rim - 0.18,
                rim,
                0.03,
                rim - 0.13,
                squareness=0.4,
            ),
            CERAMIC,
        ),
        *_faucet(0.0, -hy + 0.01, rim, sz, 0.12),
    ]


def sink_vanity(s: Size, rng: np.random.Generator) -> Parts:
    """Vanity unit: cabinet with doors, a countertop and a vessel basin."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    top = min(rng.uniform(0.72, 0.8), sz - 0.2)
    bh = rng.uniform(0.1, 0.14)
    br = min(hx * 0.7, hy * 0.8)
    parts: Parts = [
        (box((-hx + 0.01, -hy, 0.08), (hx - 0.01, hy - 0.04, top - 0.03)), BODY),
        (box((-hx + 0.03, -hy + 0.02, 0.0), (hx - 0.03, hy - 0.08, 0.08)), FRAME),
        (box((-hx, -hy, top - 0.03), (hx, hy, top)), FRAME),
        (
            vessel(
                0,
                0.02,
                (br * 0.6, br * 0.6),
                (br, br * 0.85),
                top,
                top + bh,
                0.02,
                top + 0.02,
                squareness=float(rng.uniform(0, 0.8)),
            ),
            CERAMIC,
        ),
    ]
    cols = 2 if s[0] > 0.7 else 1
    w = (2 * hx - 0.04) / cols
    for c in range(cols):
        x0 = -hx + 0.02 + c * w
        parts.append(
            (box((x0 + 0.005, hy - 0.04, 0.1), (x0 + w - 0.005, hy - 0.02, top - 0.05)), DARK)
        )
        parts.append((box_c((x0 + w / 2, hy - 0.01, top - 0.1), (0.1, 0.02, 0.015)), METAL))
    return parts + _faucet(0.0, -hy + 0.01, top, sz, min(0.14, hy * 0.5))


def sink_legs(s: Size, rng: np.random.Generator) -> Parts:
    """Utility sink: a square basin on four legs with a lower shelf."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    rim = sz - rng.uniform(0.1, 0.15)
    parts: Parts = [(m, METAL) for m in legs4(hx, hy, 0.03, 0.035, rim - 0.22)]
    parts.append(
        (
            vessel(
                0,
                0,
                (hx * 0.95, hy * 0.95),
                (hx, hy),
                rim - 0.22,
                rim,
                0.03,
                rim - 0.18,
                sections=12,
                squareness=0.9,
            ),
            CERAMIC,
        )
    )
    parts.append((box((-hx + 0.04, -hy + 0.04, 0.12), (hx - 0.04, hy - 0.04, 0.14)), FRAME))
    return parts + _faucet(0.0, -hy + 0.005, rim, sz, 0.15)


# --------------------------------------------------------------------------- bathtubs
def bathtub_builtin(s: Size, rng: np.random.Generator) -> Parts:
    """Built-in rectangular tub: a box of four walls around a floor, faucet at -x."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    t = rng.uniform(0.07, 0.11)
    floor_z = rng.uniform(0.1, 0.16)
    parts: Parts = [
        (box((-hx, -hy, 0.0), (hx, hy, floor_z)), BODY),
        (box((-hx, -hy, floor_z), (hx, -hy + t, sz)), BODY),
        (box((-hx, hy - t, floor_z), (hx, hy, sz)), BODY),
        (box((-hx, -hy + t, floor_z), (-hx + t, hy - t, sz)), BODY),
        (box((hx - t, -hy + t, floor_z), (hx, hy - t, sz)), BODY),
        (box((-hx + t, -hy + t, floor_z), (hx - t, hy - t, floor_z + 0.01)), CERAMIC),
    ]
    parts.append((cyl_z(-hx + t + 0.04, 0.0, 0.015, sz - 0.2, sz - 0.05, sections=6), METAL))
    return parts


def bathtub_freestanding(s: Size, rng: np.random.Generator) -> Parts:
    """Freestanding oval tub on four feet."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    foot_h = rng.uniform(0.08, 0.14)
    parts: Parts = [
        (
            vessel(
                0,
                0,
                (hx * 0.82, hy * 0.8),
                (hx, hy),
                foot_h,
                sz,
                0.04,
                foot_h + 0.08,
                sections=16,
                squareness=float(rng.uniform(0, 0.4)),
            ),
            CERAMIC,
        )
    ]
    for sxn in (-1.0, 1.0):
        for syn in (-1.0, 1.0):
            parts.append(
                (
                    cyl_z(sxn * hx * 0.6, syn * hy * 0.45, 0.035, 0.0, foot_h + 0.02, sections=6),
                    METAL,
                )
            )
    return parts


def bathtub_plinth(s: Size, rng: np.random.Generator) -> Parts:
    """Rounded-rectangle tub sitting on a recessed plinth, with a wall ledge at -y."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    ledge = rng.uniform(0.08, 0.14)
    plinth = rng.uniform(0.06, 0.12)
    ry = hy - ledge / 2
    cy = ledge / 2
    return [
        (box((-hx + 0.04, -hy + 0.04, 0.0), (hx - 0.04, hy - 0.04, plinth)), FRAME),
        (
            vessel(
                0,
                cy,
                (hx * 0.95, ry * 0.9),
                (hx, ry),
                plinth,
                sz,
                0.05,
                plinth + 0.08,
                sections=16,
                squareness=0.85,
            ),
            CERAMIC,
        ),
        (box((-hx, -hy, plinth), (hx, -hy + ledge, sz - 0.02)), BODY),
    ]


# ---------------------------------------------------------------------------- counters
def counter_base(s: Size, rng: np.random.Generator) -> Parts:
    """Kitchen base run: recessed plinth, cabinet body, doors and a worktop."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    top_t = rng.uniform(0.03, 0.05)
    parts: Parts = [
        (box((-hx, -hy, sz - top_t), (hx, hy, sz)), FRAME),
        (box((-hx + 0.01, -hy, 0.1), (hx - 0.01, hy - 0.06, sz - top_t)), BODY),
        (box((-hx + 0.01, -hy, 0.0), (hx - 0.01, hy - 0.12, 0.1)), DARK),
    ]
    cols = int(np.clip(round(s[0] / 0.55), 1, 5))
    w = (2 * hx - 0.04) / cols
    for c in range(cols):
        x0 = -hx + 0.02 + c * w
        parts.append(
            (
                box((x0 + 0.004, hy - 0.06, 0.11), (x0 + w - 0.004, hy - 0.04, sz - top_t - 0.01)),
                BODY,
            )
        )
        parts.append(
            (
                box_c(
                    (x0 + w / 2, hy - 0.03, sz - top_t - 0.06), (min(0.14, w * 0.4), 0.02, 0.015)
                ),
                METAL,
            )
        )
    return parts


def counter_island(s: Size, rng: np.random.Generator) -> Parts:
    """Kitchen island: a cabinet block with a worktop overhanging at +y on two legs."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    over = min(rng.uniform(0.2, 0.3), s[1] * 0.4)
    parts: Parts = [
        (box((-hx, -hy, sz - 0.04), (hx, hy, sz)), FRAME),
        (box((-hx + 0.02, -hy, 0.0), (hx - 0.02, hy - over, sz - 0.04)), BODY),
    ]
    for sxn in (-1.0, 1.0):
        cx = sxn * (hx - 0.05)
        parts.append((box((cx - 0.025, hy - 0.08, 0.0), (cx + 0.025, hy - 0.03, sz - 0.04)), METAL))
    n = int(rng.integers(2, 4))
    h = (sz - 0.12) / n
    for k in range(n):
        z0 = 0.05 + k * h
        parts.append(
            (box((-hx + 0.04, -hy, z0 + 0.005), (hx - 0.04, -hy + 0.015, z0 + h - 0.005)), DARK)
        )
    return parts


def counter_backsplash(s: Size, rng: np.random.Generator) -> Parts:
    """Counter with a drawer row, doors below and a tiled backsplash at -y."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    top = min(rng.uniform(0.86, 0.92), sz - 0.08)
    parts: Parts = [
        (box((-hx, -hy + 0.02, top - 0.04), (hx, hy, top)), FRAME),
        (box((-hx, -hy, 0.0), (hx, -hy + 0.02, sz)), DARK),
        (box((-hx + 0.01, -hy + 0.02, 0.08), (hx - 0.01, hy - 0.05, top - 0.04)), BODY),
        (box((-hx + 0.03, -hy + 0.02, 0.0), (hx - 0.03, hy - 0.1, 0.08)), FRAME),
    ]
    cols = int(np.clip(round(s[0] / 0.6), 1, 4))
    w = (2 * hx - 0.02) / cols
    for c in range(cols):
        x0 = -hx + 0.01 + c * w
        parts.append(
            (box((x0 + 0.004, hy - 0.05, top - 0.2), (x0 + w - 0.004, hy - 0.03, top - 0.05)), BODY)
        )
        parts.append(
            (box((x0 + 0.004, hy - 0.05, 0.09), (x0 + w - 0.004, hy - 0.03, top - 0.21)), BODY)
        )
        parts.append(
            (box_c((x0 + w / 2, hy - 0.015, top - 0.1), (min(0.12, w * 0.4), 0.03, 0.015)), METAL)
        )
    return parts


# ------------------------------------------------------------------------ door frames
def door_frame_plain(s: Size, rng: np.random.Generator) -> Parts:
    """Two jambs of :data:`DOOR_JAMB_WIDTH` and a header spanning the wall thickness."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    j = DOOR_JAMB_WIDTH
    return [
        (box((-hx, -hy, 0.0), (-hx + j, hy, sz)), BODY),
        (box((hx - j, -hy, 0.0), (hx, hy, sz)), BODY),
        (box((-hx + j, -hy, sz - DOOR_HEADER_HEIGHT), (hx - j, hy, sz)), BODY),
    ]


def door_frame_trimmed(s: Size, rng: np.random.Generator) -> Parts:
    """Jambs with plinth blocks and a header with a moulding on both faces."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    j = DOOR_JAMB_WIDTH
    inner = hy - 0.012
    plinth_h = rng.uniform(0.1, 0.18)
    parts: Parts = []
    for sxn in (-1.0, 1.0):
        x0, x1 = sorted((sxn * hx, sxn * (hx - j)))
        parts.append((box((x0, -inner, plinth_h), (x1, inner, sz - DOOR_HEADER_HEIGHT)), BODY))
        parts.append((box((x0, -hy, 0.0), (x1, hy, plinth_h)), FRAME))
    parts.append((box((-hx, -inner, sz - DOOR_HEADER_HEIGHT), (hx, inner, sz - 0.03)), BODY))
    parts.append((box((-hx, -hy, sz - 0.03), (hx, hy, sz)), FRAME))
    return parts
