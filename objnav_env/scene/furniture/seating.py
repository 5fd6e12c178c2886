"""Shape builders for chairs, sofas, beds, tables and desks.

Each builder takes the object's size ``(sx, sy, sz)`` (metres) and a generator for
small details, and returns ``(mesh, shade)`` pairs in the local frame of
:mod:`objnav_env.scene.furniture.catalog`: origin at the centre of the footprint on the
bottom face, z up, the front (seat, mattress foot, user side) towards local +y.
"""

from __future__ import annotations

import numpy as np

from objnav_env.scene.furniture.prims import box, box_c, cyl_z, legs4, rotated_box_z
from objnav_env.scene.geometry import Mesh

Size = tuple[float, float, float]
Parts = list[tuple[Mesh, float]]

LEG, FRAME, BODY, SOFT, ACCENT = 0.55, 0.85, 1.0, 1.15, 0.7


# ----------------------------------------------------------------------------- chairs
def chair_four_leg(s: Size, rng: np.random.Generator) -> Parts:
    """Four legs, a seat and a slatted or solid backrest."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    seat_h = min(rng.uniform(0.42, 0.48), sz * 0.55)
    t = rng.uniform(0.03, 0.045)
    inset = rng.uniform(0.0, 0.02)
    parts: Parts = [
        (m, LEG)
        for m in legs4(hx, hy, inset, t, seat_h - 0.04, round_legs=bool(rng.random() < 0.4))
    ]
    parts.append((box((-hx, -hy, seat_h - 0.04), (hx, hy, seat_h)), SOFT))
    y0 = -hy + inset
    for sxn in (-1.0, 1.0):
        cx = sxn * (hx - inset - t / 2)
        parts.append((box((cx - t / 2, y0, seat_h), (cx + t / 2, y0 + t, sz)), LEG))
    n_slats = int(rng.integers(1, 4))
    z_lo, z_hi = seat_h + 0.12, sz - 0.01
    slat_h = (z_hi - z_lo) / (2 * n_slats - 1) if n_slats > 1 else (z_hi - z_lo) * 0.5
    for k in range(n_slats):
        top = z_hi - k * 2 * slat_h
        parts.append(
            (box((-hx + inset + t, y0, top - slat_h), (hx - inset - t, y0 + 0.025, top)), FRAME)
        )
    return parts


def chair_stool_back(s: Size, rng: np.random.Generator) -> Parts:
    """A bar-stool-like chair: round base, column, round seat and a small backrest."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    r = min(hx, hy)
    seat_h = min(rng.uniform(0.45, 0.55), sz * 0.65)
    parts: Parts = [
        (cyl_z(0, 0, r * rng.uniform(0.75, 0.95), 0.0, 0.03), LEG),
        (cyl_z(0, 0, 0.03, 0.03, seat_h - 0.05, sections=8), LEG),
        (cyl_z(0, 0, r, seat_h - 0.05, seat_h, sections=12), SOFT),
    ]
    bw = hx * rng.uniform(0.55, 0.9)
    parts.append((box((-0.02, -hy, seat_h), (0.02, -hy + 0.03, sz - 0.12)), LEG))
    parts.append((box((-bw, -hy, sz - 0.18), (bw, -hy + 0.035, sz)), FRAME))
    return parts


def chair_armchair(s: Size, rng: np.random.Generator) -> Parts:
    """An upholstered armchair on short legs."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    leg_h = rng.uniform(0.06, 0.14)
    seat_h = min(rng.uniform(0.4, 0.46), sz - 0.3)
    arm_w = rng.uniform(0.08, 0.14)
    arm_h = min(seat_h + rng.uniform(0.15, 0.25), sz - 0.08)
    back_d = rng.uniform(0.14, 0.2)
    parts: Parts = [(m, LEG) for m in legs4(hx, hy, 0.03, 0.04, leg_h)]
    parts.append((box((-hx, -hy, leg_h), (hx, hy, seat_h - 0.1)), BODY))
    parts.append(
        (
            box((-hx + arm_w + 0.01, -hy + back_d, seat_h - 0.1), (hx - arm_w - 0.01, hy, seat_h)),
            SOFT,
        )
    )
    for sxn in (-1.0, 1.0):
        x0, x1 = sorted((sxn * hx, sxn * (hx - arm_w)))
        parts.append((box((x0, -hy + back_d * 0.5, seat_h - 0.1), (x1, hy, arm_h)), BODY))
    parts.append((box((-hx, -hy, seat_h - 0.1), (hx, -hy + back_d, sz)), BODY))
    return parts


def chair_office(s: Size, rng: np.random.Generator) -> Parts:
    """An office chair: five-spoke base, column, seat, back and optional armrests."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    r = min(hx, hy) - 0.03
    seat_h = min(rng.uniform(0.44, 0.52), sz * 0.55)
    phase = rng.uniform(0, 2 * np.pi / 5)
    parts: Parts = []
    for k in range(5):
        a = phase + 2 * np.pi * k / 5
        parts.append(
            (
                rotated_box_z((0.5 * r * np.cos(a), 0.5 * r * np.sin(a), 0.02), (r, 0.04, 0.04), a),
                LEG,
            )
        )
    parts.append((cyl_z(0, 0, 0.03, 0.04, seat_h - 0.07, sections=8), LEG))
    parts.append((box((-hx + 0.02, -hy + 0.05, seat_h - 0.07), (hx - 0.02, hy, seat_h)), SOFT))
    parts.append(
        (box((-0.025, -hy + 0.01, seat_h - 0.07), (0.025, -hy + 0.05, seat_h + 0.15)), LEG)
    )
    parts.append((box((-hx * 0.85, -hy, seat_h + 0.12), (hx * 0.85, -hy + 0.06, sz)), SOFT))
    if rng.random() < 0.6:
        for sxn in (-1.0, 1.0):
            x0, x1 = sorted((sxn * (hx - 0.01), sxn * (hx - 0.05)))
            parts.append((box((x0, -hy + 0.15, seat_h), (x1, -hy + 0.19, seat_h + 0.2)), LEG))
            parts.append(
                (box((x0, -hy + 0.1, seat_h + 0.2), (x1, hy - 0.08, seat_h + 0.23)), ACCENT)
            )
    return parts


# ------------------------------------------------------------------------------ sofas
def _sofa_cushions(
    x0: float, x1: float, y0: float, y1: float, z0: float, z1: float, n: int
) -> list[Mesh]:
    gap = 0.012
    w = (x1 - x0 - gap * (n - 1)) / n
    return [box((x0 + k * (w + gap), y0, z0), (x0 + k * (w + gap) + w, y1, z1)) for k in range(n)]


def sofa_armed(s: Size, rng: np.random.Generator) -> Parts:
    """A classic sofa: base, two arms, back frame, seat and back cushions."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    leg_h = rng.uniform(0.04, 0.1)
    seat_h = rng.uniform(0.42, 0.47)
    arm_w = rng.uniform(0.12, 0.22)
    arm_h = min(seat_h + rng.uniform(0.15, 0.25), sz - 0.05)
    back_d = rng.uniform(0.16, 0.24)
    n = int(np.clip(round(s[0] / 0.7 + rng.uniform(-0.5, 0.5)), 2, 4))
    parts: Parts = [(m, LEG) for m in legs4(hx, hy, 0.04, 0.05, leg_h)]
    parts.append((box((-hx, -hy, leg_h), (hx, hy, seat_h - 0.12)), BODY))
    for sxn in (-1.0, 1.0):
        x0, x1 = sorted((sxn * hx, sxn * (hx - arm_w)))
        parts.append((box((x0, -hy, seat_h - 0.12), (x1, hy, arm_h)), BODY))
    parts.append((box((-hx + arm_w, -hy, seat_h - 0.12), (hx - arm_w, -hy + back_d, sz)), BODY))
    xi0, xi1 = -hx + arm_w + 0.005, hx - arm_w - 0.005
    parts += [
        (m, SOFT)
        for m in _sofa_cushions(xi0, xi1, -hy + back_d, hy - 0.01, seat_h - 0.12, seat_h, n)
    ]
    back_top = min(sz - 0.04, seat_h + rng.uniform(0.3, 0.4))
    parts += [
        (m, SOFT)
        for m in _sofa_cushions(xi0, xi1, -hy + back_d, -hy + back_d + 0.13, seat_h, back_top, n)
    ]
    return parts


def sofa_armless(s: Size, rng: np.random.Generator) -> Parts:
    """A modern armless sofa on tall round legs with a slab back and throw pillows."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    leg_h = rng.uniform(0.12, 0.2)
    seat_h = rng.uniform(0.42, 0.48)
    back_d = rng.uniform(0.14, 0.2)
    n = int(np.clip(round(s[0] / 0.8 + rng.uniform(-0.5, 0.5)), 1, 3))
    parts: Parts = [(m, LEG) for m in legs4(hx, hy, 0.06, 0.04, leg_h, round_legs=True)]
    parts.append((box((-hx, -hy, leg_h), (hx, hy, seat_h - 0.1)), BODY))
    parts += [(m, SOFT) for m in _sofa_cushions(-hx, hx, -hy + back_d, hy, seat_h - 0.1, seat_h, n)]
    parts.append((box((-hx, -hy, seat_h - 0.1), (hx, -hy + back_d, sz)), BODY))
    ph = min(0.34, sz - seat_h - 0.02)
    for sxn in (-1.0, 1.0):
        if rng.random() < 0.75:
            cx = sxn * (hx - 0.19 - rng.uniform(0.0, 0.1))
            parts.append(
                (box_c((cx, -hy + back_d + 0.06, seat_h + ph / 2), (0.36, 0.1, ph)), ACCENT)
            )
    return parts


def sofa_sectional(s: Size, rng: np.random.Generator) -> Parts:
    """An L-shaped sectional: a main seat along the back and a chaise on one side."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    side = 1.0 if rng.random() < 0.5 else -1.0
    seat_h = rng.uniform(0.4, 0.46)
    back_d = rng.uniform(0.16, 0.22)
    d_main = min(rng.uniform(0.85, 0.95), s[1] - 0.45)
    cw = min(rng.uniform(0.7, 0.85), s[0] * 0.4)
    arm_w = rng.uniform(0.12, 0.2)
    base_h = 0.08
    parts: Parts = [(box((-hx, -hy, 0.0), (hx, -hy + d_main, base_h)), LEG)]
    cx0, cx1 = sorted((side * hx, side * (hx - cw)))
    parts.append((box((cx0, -hy + d_main, 0.0), (cx1, hy, base_h)), LEG))
    parts.append((box((-hx, -hy, base_h), (hx, -hy + d_main, seat_h - 0.12)), BODY))
    parts.append((box((cx0, -hy + d_main, base_h), (cx1, hy, seat_h - 0.12)), BODY))
    ax0, ax1 = sorted((-side * hx, -side * (hx - arm_w)))
    parts.append((box((ax0, -hy, seat_h - 0.12), (ax1, -hy + d_main, seat_h + 0.2)), BODY))
    parts.append((box((-hx, -hy, seat_h - 0.12), (hx, -hy + back_d, sz)), BODY))
    main_x0, main_x1 = sorted((-side * (hx - arm_w), side * (hx - cw)))
    n = int(np.clip(round((main_x1 - main_x0) / 0.7), 1, 3))
    parts += [
        (m, SOFT)
        for m in _sofa_cushions(
            main_x0, main_x1, -hy + back_d, -hy + d_main, seat_h - 0.12, seat_h, n
        )
    ]
    parts.append((box((cx0, -hy + back_d, seat_h - 0.12), (cx1, hy, seat_h)), SOFT))
    return parts


# ------------------------------------------------------------------------------- beds
def _mattress(
    hx: float, hy: float, y_head: float, z0: float, z1: float, rng: np.random.Generator
) -> Parts:
    """Mattress, pillows at the head (-y) and a blanket over the foot half."""
    parts: Parts = [(box((-hx + 0.02, y_head, z0), (hx - 0.02, hy - 0.02, z1)), SOFT)]
    n_pillows = 2 if hx > 0.6 else 1
    pw = (2 * hx - 0.12 - 0.04 * (n_pillows - 1)) / n_pillows
    for k in range(n_pillows):
        x0 = -hx + 0.06 + k * (pw + 0.04)
        parts.append((box((x0, y_head + 0.04, z1), (x0 + pw, y_head + 0.4, z1 + 0.1)), SOFT))
    if rng.random() < 0.8:
        y0 = y_head + (hy - y_head) * rng.uniform(0.3, 0.5)
        parts.append(
            (box((-hx + 0.005, y0, z1 - 0.12), (hx - 0.005, hy - 0.005, z1 + 0.03)), ACCENT)
        )
    return parts


def bed_frame(s: Size, rng: np.random.Generator) -> Parts:
    """Bed with a slab headboard at -y, a frame on short legs, mattress and pillows."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    leg_h = rng.uniform(0.08, 0.18)
    frame_top = leg_h + rng.uniform(0.15, 0.22)
    mat_top = min(frame_top + rng.uniform(0.18, 0.25), sz - 0.14)
    y_head = -hy + 0.06
    parts: Parts = [(box((-hx, -hy, 0.0), (hx, y_head, sz)), FRAME)]
    parts += [(m, LEG) for m in legs4(hx, hy, 0.02, 0.06, leg_h)]
    parts.append((box((-hx, y_head, leg_h), (hx, hy, frame_top)), FRAME))
    return parts + _mattress(hx, hy, y_head + 0.01, frame_top, mat_top, rng)


def bed_platform(s: Size, rng: np.random.Generator) -> Parts:
    """Low platform bed with a wide upholstered headboard."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    base_top = rng.uniform(0.2, 0.3)
    mat_top = min(base_top + rng.uniform(0.15, 0.22), sz - 0.12)
    y_head = -hy + 0.1
    parts: Parts = [
        (box((-hx, -hy, 0.0), (hx, y_head, sz)), SOFT),
        (box((-hx + 0.05, y_head, 0.0), (hx - 0.05, hy - 0.05, 0.06)), LEG),
        (box((-hx, y_head, 0.06), (hx, hy, base_top)), FRAME),
    ]
    return parts + _mattress(hx, hy, y_head, base_top, mat_top, rng)


def bed_posts(s: Size, rng: np.random.Generator) -> Parts:
    """Bed with four posts, head- and footboard and side rails."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    t = rng.uniform(0.05, 0.07)
    rail0, rail1 = rng.uniform(0.15, 0.22), rng.uniform(0.32, 0.38)
    foot_h = min(rail1 + rng.uniform(0.12, 0.3), sz - 0.1)
    mat_top = min(rail1 + rng.uniform(0.18, 0.24), sz - 0.12)
    parts: Parts = []
    for sxn in (-1.0, 1.0):
        x0, x1 = sorted((sxn * hx, sxn * (hx - t)))
        parts.append((box((x0, -hy, 0.0), (x1, -hy + t, sz)), FRAME))
        parts.append((box((x0, hy - t, 0.0), (x1, hy, foot_h)), FRAME))
        parts.append((box((x0, -hy + t, rail0), (x1, hy - t, rail1)), FRAME))
    parts.append((box((-hx + t, -hy + 0.01, rail1), (hx - t, -hy + t - 0.01, sz - 0.06)), BODY))
    parts.append((box((-hx + t, hy - t + 0.01, rail0), (hx - t, hy - 0.01, foot_h - 0.04)), BODY))
    parts.append((box((-hx + t, -hy + t, rail0), (hx - t, hy - t, rail1)), LEG))
    return parts + _mattress(hx - t + 0.02, hy - t, -hy + t, rail1, mat_top, rng)


# ----------------------------------------------------------------------------- tables
def table_four_leg(s: Size, rng: np.random.Generator) -> Parts:
    """Rectangular table: top, four legs, optional apron."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    top_t = rng.uniform(0.03, 0.05)
    inset = rng.uniform(0.02, 0.08)
    t = rng.uniform(0.04, 0.07)
    parts: Parts = [(box((-hx, -hy, sz - top_t), (hx, hy, sz)), BODY)]
    parts += [
        (m, LEG) for m in legs4(hx, hy, inset, t, sz - top_t, round_legs=bool(rng.random() < 0.3))
    ]
    if rng.random() < 0.6:
        a = inset + t / 2
        parts.append(
            (
                box((-hx + a, -hy + a, sz - top_t - 0.08), (hx - a, -hy + a + 0.02, sz - top_t)),
                FRAME,
            )
        )
        parts.append(
            (box((-hx + a, hy - a - 0.02, sz - top_t - 0.08), (hx - a, hy - a, sz - top_t)), FRAME)
        )
    return parts


def table_pedestal(s: Size, rng: np.random.Generator) -> Parts:
    """Round pedestal table."""
    r = min(s[0], s[1]) / 2
    sz = s[2]
    return [
        (cyl_z(0, 0, r, sz - 0.04, sz, sections=12), BODY),
        (cyl_z(0, 0, rng.uniform(0.04, 0.07), 0.04, sz - 0.04, sections=8), LEG),
        (cyl_z(0, 0, r * rng.uniform(0.4, 0.6), 0.0, 0.04, sections=12), LEG),
    ]


def table_trestle(s: Size, rng: np.random.Generator) -> Parts:
    """Trestle table: two panel legs on feet, a stretcher and a top."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    inset = rng.uniform(0.08, 0.2)
    parts: Parts = [(box((-hx, -hy, sz - 0.04), (hx, hy, sz)), BODY)]
    for sxn in (-1.0, 1.0):
        cx = sxn * (hx - inset)
        parts.append((box((cx - 0.03, -hy + 0.12, 0.04), (cx + 0.03, hy - 0.12, sz - 0.04)), LEG))
        parts.append((box((cx - 0.04, -hy + 0.04, 0.0), (cx + 0.04, hy - 0.04, 0.04)), LEG))
    parts.append((box((-hx + inset, -0.025, 0.25), (hx - inset, 0.025, 0.32)), FRAME))
    return parts


def table_coffee(s: Size, rng: np.random.Generator) -> Parts:
    """Low coffee table with a lower shelf."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    t = rng.uniform(0.035, 0.05)
    parts: Parts = [(box((-hx, -hy, sz - 0.035), (hx, hy, sz)), BODY)]
    parts += [(m, LEG) for m in legs4(hx, hy, 0.02, t, sz - 0.035)]
    shelf_z = rng.uniform(0.06, 0.14)
    parts.append(
        (
            box((-hx + 0.02 + t, -hy + 0.02, shelf_z), (hx - 0.02 - t, hy - 0.02, shelf_z + 0.02)),
            ACCENT,
        )
    )
    return parts


# ------------------------------------------------------------------------------ desks
def desk_legs(s: Size, rng: np.random.Generator) -> Parts:
    """Desk: top, four legs, optional modesty panel at the back (-y)."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    parts: Parts = [(box((-hx, -hy, sz - 0.03), (hx, hy, sz)), BODY)]
    parts += [(m, LEG) for m in legs4(hx, hy, 0.02, 0.045, sz - 0.03)]
    if rng.random() < 0.6:
        parts.append(
            (box((-hx + 0.07, -hy + 0.03, sz * 0.45), (hx - 0.07, -hy + 0.05, sz - 0.03)), FRAME)
        )
    return parts


def desk_pedestal(s: Size, rng: np.random.Generator) -> Parts:
    """Desk with a drawer pedestal on one side and a panel leg on the other."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    side = 1.0 if rng.random() < 0.5 else -1.0
    pw = min(rng.uniform(0.38, 0.45), s[0] * 0.4)
    x0, x1 = sorted((side * hx, side * (hx - pw)))
    parts: Parts = [(box((-hx, -hy, sz - 0.03), (hx, hy, sz)), BODY)]
    parts.append((box((x0, -hy, 0.0), (x1, hy - 0.02, sz - 0.03)), FRAME))
    n = int(rng.integers(2, 4))
    dh = (sz - 0.08) / n
    for k in range(n):
        z0 = 0.03 + k * dh
        parts.append(
            (box((x0 + 0.02, hy - 0.02, z0 + 0.01), (x1 - 0.02, hy, z0 + dh - 0.01)), ACCENT)
        )
    px0, px1 = sorted((-side * hx, -side * (hx - 0.04)))
    parts.append((box((px0, -hy + 0.02, 0.0), (px1, hy - 0.02, sz - 0.03)), FRAME))
    return parts


def desk_panel_riser(s: Size, rng: np.random.Generator) -> Parts:
    """Desk with two side panels, a back panel and a monitor riser on top."""
    hx, hy, sz = s[0] / 2, s[1] / 2, s[2]
    top = min(rng.uniform(0.72, 0.76), sz - 0.1)
    parts: Parts = [(box((-hx, -hy, top - 0.03), (hx, hy, top)), BODY)]
    for sxn in (-1.0, 1.0):
        x0, x1 = sorted((sxn * hx, sxn * (hx - 0.03)))
        parts.append((box((x0, -hy, 0.0), (x1, hy, top - 0.03)), FRAME))
    parts.append((box((-hx + 0.03, -hy, 0.3), (hx - 0.03, -hy + 0.02, top - 0.03)), FRAME))
    rw = hx * rng.uniform(0.5, 0.85)
    parts.append((box((-rw, -hy + 0.02, top), (rw, -hy + 0.27, sz)), ACCENT))
    return parts
