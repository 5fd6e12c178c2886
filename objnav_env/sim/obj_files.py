"""Wavefront OBJ files of scene meshes, for renderers that load meshes by file (EGL)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def box_uvs(triangles: np.ndarray, scale: float) -> np.ndarray:
    """Box-projected UVs (metres / scale) for unshared triangle vertices (T, 3, 3)."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    dominant = np.abs(normals).argmax(axis=1)
    # Project each triangle on the plane orthogonal to its dominant normal axis.
    axes = np.array([[1, 2], [0, 2], [0, 1]])[dominant]
    uvs = np.take_along_axis(triangles, np.repeat(axes[:, None, :], 3, axis=1), axis=2)
    return (uvs / max(scale, 1e-3)).reshape(-1, 2)


def write_obj(path: Path, vertices: np.ndarray, uvs: np.ndarray, normals: np.ndarray) -> None:
    """Write unshared triangle vertices (3 per face, in order) as a Wavefront OBJ file."""
    faces = np.arange(1, len(vertices) + 1).reshape(-1, 3)
    lines = [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vertices]
    lines += [f"vt {u:.5f} {v:.5f}" for u, v in uvs]
    lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in normals]
    lines += [f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
