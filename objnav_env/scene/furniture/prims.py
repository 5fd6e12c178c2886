"""Low-poly mesh primitives for procedural furniture.

Every helper returns a :class:`~objnav_env.scene.geometry.Mesh` in the furniture object's local
frame (origin at the centre of the footprint on the bottom face, z up, metres).
Primitives are placed by their *extents* (min/max corners, centre + radius) so
that the builders can reason about the object's size box directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import trimesh

from objnav_env.scene.geometry import Mesh

#: Number of sides of round parts (legs, pots, poles). Keeps triangle counts low.
ROUND_SECTIONS = 10


def box(lo: Sequence[float], hi: Sequence[float]) -> Mesh:
    """An axis-aligned box spanning ``lo`` .. ``hi`` (x, y, z corners, metres)."""
    lo_a = np.asarray(lo, dtype=float)
    hi_a = np.asarray(hi, dtype=float)
    extents = np.maximum(hi_a - lo_a, 1e-4)
    return Mesh.box(extents).translated((lo_a + hi_a) / 2.0)


def box_c(center: Sequence[float], extents: Sequence[float]) -> Mesh:
    """An axis-aligned box from its centre and full extents (metres)."""
    c = np.asarray(center, dtype=float)
    e = np.asarray(extents, dtype=float) / 2.0
    return box(c - e, c + e)


def cyl_z(
    cx: float, cy: float, radius: float, z0: float, z1: float, sections: int = ROUND_SECTIONS
) -> Mesh:
    """A vertical cylinder with axis at (cx, cy), from height z0 to z1 (metres)."""
    height = max(z1 - z0, 1e-4)
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return Mesh.from_trimesh(mesh).translated((cx, cy, z0 + height / 2.0))


def cyl_axis(
    p0: Sequence[float], p1: Sequence[float], radius: float, sections: int = ROUND_SECTIONS
) -> Mesh:
    """A cylinder of ``radius`` whose axis runs from point ``p0`` to ``p1`` (metres).

    The caps' rims stick out of the segment's bounding box by ``radius``; the caller
    keeps that margin to the object's size box.
    """
    segment = np.asarray([p0, p1], dtype=float)
    return Mesh.from_trimesh(
        trimesh.creation.cylinder(radius=radius, segment=segment, sections=sections)
    )


def cone_z(
    cx: float, cy: float, radius: float, z0: float, z1: float, sections: int = ROUND_SECTIONS
) -> Mesh:
    """An upright cone: base disc of ``radius`` at z0, apex at z1 (metres)."""
    height = max(z1 - z0, 1e-4)
    mesh = trimesh.creation.cone(radius=radius, height=height, sections=sections)
    return Mesh.from_trimesh(mesh).translated((cx, cy, z0))


def frustum_z(
    cx: float,
    cy: float,
    r0: float,
    r1: float,
    z0: float,
    z1: float,
    sections: int = ROUND_SECTIONS,
) -> Mesh:
    """A closed truncated cone: radius r0 at z0, radius r1 at z1 (metres)."""
    mesh = cyl_z(0.0, 0.0, 1.0, 0.0, 1.0, sections)
    v = mesh.vertices.copy()
    t = v[:, 2]
    scale = r0 + (r1 - r0) * t
    v[:, 0] *= scale
    v[:, 1] *= scale
    v[:, 2] = z0 + (z1 - z0) * t
    return Mesh(v + (cx, cy, 0.0), mesh.faces)


def ellipsoid(center: Sequence[float], radii: Sequence[float], subdivisions: int = 1) -> Mesh:
    """A low-poly ellipsoid (80 triangles, 20 with ``subdivisions=0``), semi-axes ``radii`` (m)."""
    unit = _unit_sphere(subdivisions)
    v = unit.vertices * np.asarray(radii, dtype=float) + np.asarray(center, dtype=float)
    return Mesh(v, unit.faces)


@lru_cache(maxsize=4)
def _unit_sphere(subdivisions: int) -> Mesh:
    sphere = Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=subdivisions))
    sphere.vertices.flags.writeable = False
    sphere.faces.flags.writeable = False
    return sphere


def rotated_box_z(
    center: Sequence[float], extents: Sequence[float], yaw: float, tilt: float = 0.0
) -> Mesh:
    """A box tilted by ``tilt`` about its local x, then yawed by ``yaw`` about z (radians)."""
    rx = trimesh.transformations.rotation_matrix(tilt, (1.0, 0.0, 0.0))
    rz = trimesh.transformations.rotation_matrix(yaw, (0.0, 0.0, 1.0))
    mesh = Mesh.box(np.asarray(extents, dtype=float)).transformed(rz @ rx)
    return mesh.translated(np.asarray(center, dtype=float))


def legs4(
    hx: float, hy: float, inset: float, thick: float, z1: float, round_legs: bool = False
) -> list[Mesh]:
    """Four legs at the corners of a rectangle of half sizes (hx, hy), from z=0 to z1.

    Args:
        hx: half width of the leg rectangle's outer edge, metres.
        hy: half depth of the leg rectangle's outer edge, metres.
        inset: distance from that outer edge to the leg's outer face, metres.
        thick: leg thickness (square side or diameter), metres.
        z1: leg top height, metres.
        round_legs: cylinders (8 sections) instead of square legs.
    """
    out: list[Mesh] = []
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            cx = sx * (hx - inset - thick / 2.0)
            cy = sy * (hy - inset - thick / 2.0)
            if round_legs:
                out.append(cyl_z(cx, cy, thick / 2.0, 0.0, z1, sections=8))
            else:
                out.append(box_c((cx, cy, z1 / 2.0), (thick, thick, z1)))
    return out


def _superellipse(sections: int, squareness: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit super-ellipse outline: cos/sin-like coordinates, each in [-1, 1].

    ``squareness`` 0 is an ellipse; towards 1 the outline becomes a rounded rectangle.
    """
    theta = np.linspace(0.0, 2.0 * np.pi, sections, endpoint=False)
    e = 1.0 - 0.85 * float(np.clip(squareness, 0.0, 1.0))
    c, s = np.cos(theta), np.sin(theta)
    return np.sign(c) * np.abs(c) ** e, np.sign(s) * np.abs(s) ** e


def oval_frustum(
    cx: float,
    cy: float,
    r0: tuple[float, float],
    r1: tuple[float, float],
    z0: float,
    z1: float,
    sections: int = 12,
    squareness: float = 0.0,
) -> Mesh:
    """A closed solid with (x, y) semi-axes ``r0`` at z0 and ``r1`` at z1 (metres)."""
    ux, uy = _superellipse(sections, squareness)
    ring0 = np.column_stack([cx + r0[0] * ux, cy + r0[1] * uy, np.full(sections, z0)])
    ring1 = np.column_stack([cx + r1[0] * ux, cy + r1[1] * uy, np.full(sections, z1)])
    verts = np.vstack([ring0, ring1, [[cx, cy, z0], [cx, cy, z1]]])
    i = np.arange(sections)
    j = (i + 1) % sections
    n = sections
    side = np.concatenate([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    bottom = np.column_stack([np.full(n, 2 * n), j, i])
    top = np.column_stack([np.full(n, 2 * n + 1), n + i, n + j])
    return Mesh.of(verts, np.vstack([side, bottom, top]))


def vessel(
    cx: float,
    cy: float,
    r_bottom: tuple[float, float],
    r_top: tuple[float, float],
    z0: float,
    z1: float,
    wall: float,
    floor_z: float,
    sections: int = 12,
    squareness: float = 0.0,
) -> Mesh:
    """An open vessel (basin, tub, pot): outer wall, rim, inner wall and inner floor.

    Args:
        cx: centre x, metres.
        cy: centre y, metres.
        r_bottom: outer (x, y) semi-axes at the bottom z0, metres.
        r_top: outer (x, y) semi-axes at the rim z1, metres.
        z0: bottom height, metres.
        z1: rim height, metres.
        wall: wall thickness at the rim, metres.
        floor_z: height of the inner floor, metres (z0 < floor_z < z1).
        sections: outline vertices.
        squareness: 0 round/oval, up to 1 rounded rectangle.
    """
    ux, uy = _superellipse(sections, squareness)
    n = sections

    def ring(rx: float, ry: float, z: float) -> np.ndarray:
        return np.column_stack([cx + rx * ux, cy + ry * uy, np.full(n, z)])

    t = (floor_z - z0) / max(z1 - z0, 1e-6)
    in_top = (max(r_top[0] - wall, 0.01), max(r_top[1] - wall, 0.01))
    r_floor = (
        r_bottom[0] + (r_top[0] - r_bottom[0]) * t - wall,
        r_bottom[1] + (r_top[1] - r_bottom[1]) * t - wall,
    )
    r_floor = (max(r_floor[0], 0.01), max(r_floor[1], 0.01))
    verts = np.vstack(
        [
            ring(*r_bottom, z0),
            ring(*r_top, z1),
            ring(*in_top, z1),
            ring(*r_floor, floor_z),
            [[cx, cy, z0], [cx, cy, floor_z]],
        ]
    )
    i = np.arange(n)
    j = (i + 1) % n

    def band(a: int, b: int) -> np.ndarray:
        return np.concatenate(
            [
                np.column_stack([a * n + i, a * n + j, b * n + j]),
                np.column_stack([a * n + i, b * n + j, b * n + i]),
            ]
        )

    faces = np.vstack(
        [
            band(0, 1),  # outer wall
            band(1, 2),  # rim
            band(2, 3),  # inner wall
            np.column_stack([np.full(n, 4 * n), j, i]),  # bottom
            np.column_stack([np.full(n, 4 * n + 1), 3 * n + i, 3 * n + j]),  # inner floor
        ]
    )
    return Mesh.of(verts, faces)


def fill_xy_top(meshes: list[Mesh], hx: float, hy: float, z0: float, z1: float) -> list[Mesh]:
    """Scale a group (per axis) so it reaches exactly ``|x| = hx``, ``|y| = hy`` and z = z1.

    x and y scale about the vertical axis through the origin, z about height ``z0``
    (its bottom stays put). For randomly arranged parts (leaves, foliage blobs) so the
    object fills its size box.
    """
    verts = np.vstack([m.vertices for m in meshes])
    sx = hx / max(np.abs(verts[:, 0]).max(), 1e-9)
    sy = hy / max(np.abs(verts[:, 1]).max(), 1e-9)
    sz = (z1 - z0) / max(verts[:, 2].max() - z0, 1e-9)
    out = []
    for m in meshes:
        v = m.vertices.copy()
        v[:, 0] *= sx
        v[:, 1] *= sy
        v[:, 2] = z0 + (v[:, 2] - z0) * sz
        out.append(Mesh(v, m.faces))
    return out


def fit_group(meshes: list[Mesh], lo: Sequence[float], hi: Sequence[float]) -> list[Mesh]:
    """Scale and shift a group of meshes (jointly, per axis) to fit inside ``lo``..``hi``.

    Axes already inside the box are left alone; only offending axes are shrunk about
    the box centre (x, y) or mapped into the box (z).
    """
    verts = np.vstack([m.vertices for m in meshes])
    vlo, vhi = verts.min(axis=0), verts.max(axis=0)
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    scale = np.ones(3)
    shift = np.zeros(3)
    for axis in range(3):
        if vlo[axis] >= lo_a[axis] and vhi[axis] <= hi_a[axis]:
            continue
        span = max(vhi[axis] - vlo[axis], 1e-9)
        s = min(1.0, (hi_a[axis] - lo_a[axis]) / span)
        scale[axis] = s
        # Place the scaled range inside [lo, hi], as close to where it was as possible.
        new_lo = np.clip(vlo[axis] * s, lo_a[axis], hi_a[axis] - span * s)
        shift[axis] = new_lo - vlo[axis] * s
    out = []
    for m in meshes:
        out.append(Mesh(m.vertices * scale + shift, m.faces))
    return out
