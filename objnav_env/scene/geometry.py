"""The triangle mesh every part of a scene is made of: two arrays and nothing cached.

Scenes are rebuilt from their specs whenever an env enters an apartment, thousands of small
pieces each time. Building them as :class:`trimesh.Trimesh` objects cost about 0.1 ms of
bookkeeping per piece (tracked arrays, hashed caches, colour visuals), most of a scene's build.
:class:`Mesh` holds only what the renderer, the navigation grid and the visibility tests read.
Its transforms do the same arithmetic as ``trimesh``'s, so the vertices are the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

#: How far from the identity a transform may be and still leave vertices untouched (trimesh's
#: tolerance, kept so that meshes built either way are the same bits).
_IDENTITY_TOLERANCE = 1e-8


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh.

    Attributes:
        vertices: (V, 3) float64 positions, metres, in the frame its owner names.
        faces: (F, 3) int64 vertex indices, counter-clockwise seen from outside.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @classmethod
    def of(cls, vertices: np.ndarray, faces: np.ndarray) -> Mesh:
        """A mesh of copies of the arrays, as float64 vertices and int64 faces.

        Raises:
            ValueError: on arrays that are not (V, 3) and (F, 3).
        """
        v = np.array(vertices, dtype=np.float64, order="C")
        f = np.array(faces, dtype=np.int64, order="C")
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"need (V, 3) vertices and (F, 3) faces, got {v.shape} and {f.shape}")
        return cls(v, f)

    @classmethod
    def from_trimesh(cls, mesh: trimesh.Trimesh) -> Mesh:
        """The vertices and faces of a trimesh (copied)."""
        return cls.of(np.asarray(mesh.vertices), np.asarray(mesh.faces))

    @classmethod
    def box(cls, extents: tuple[float, float, float] | np.ndarray) -> Mesh:
        """An axis-aligned box of ``extents`` (x, y, z, metres) centred on the origin.

        The vertex and face order are trimesh's (``trimesh.creation.box``).
        """
        extents = np.asarray(extents, dtype=np.float64)
        if extents.shape != (3,):
            raise ValueError(f"extents must be (3,), got shape {extents.shape}")
        return cls(_UNIT_BOX_VERTICES * extents, _UNIT_BOX_FACES)

    @property
    def triangles(self) -> np.ndarray:
        """(F, 3, 3) float64 corner positions of every face, metres."""
        return self.vertices[self.faces]

    def transformed(self, matrix: np.ndarray) -> Mesh:
        """This mesh moved by a homogeneous 4×4 transform (faces flipped if it mirrors)."""
        matrix = np.asarray(matrix, dtype=np.float64)
        if matrix.shape != (4, 4):
            raise ValueError(f"a transform is a 4×4 matrix, got shape {matrix.shape}")
        if np.abs(matrix - np.eye(4)).max() < _IDENTITY_TOLERANCE:
            return self
        stack = np.column_stack((self.vertices, np.ones(len(self.vertices))))
        vertices = np.ascontiguousarray(np.dot(matrix, stack.T).T[:, :3])
        faces = self.faces
        if np.linalg.det(matrix[:3, :3]) < 0:
            faces = np.ascontiguousarray(faces[:, ::-1])
        return Mesh(vertices, faces)

    def translated(self, offset: tuple[float, float, float] | np.ndarray) -> Mesh:
        """This mesh moved by ``offset`` (x, y, z, metres)."""
        matrix = np.eye(4)
        matrix[:3, 3] = offset
        return self.transformed(matrix)


_TRIMESH_BOX = trimesh.creation.box()
#: trimesh's unit cube, centred on the origin; read-only, shared by every box.
_UNIT_BOX_VERTICES = np.array(_TRIMESH_BOX.vertices, dtype=np.float64)
_UNIT_BOX_FACES = np.array(_TRIMESH_BOX.faces, dtype=np.int64)
_UNIT_BOX_VERTICES.flags.writeable = False
_UNIT_BOX_FACES.flags.writeable = False
del _TRIMESH_BOX
