"""The plain scene mesh builds the same bits as trimesh, whose arithmetic it replaces."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from objnav_env.scene.geometry import Mesh
from objnav_env.scene.meshes import pose_matrix


def _trimesh_of(mesh: Mesh) -> trimesh.Trimesh:
    return trimesh.Trimesh(vertices=mesh.vertices.copy(), faces=mesh.faces.copy(), process=False)


def test_a_box_has_trimesh_vertices_and_faces():
    ours = Mesh.box((0.8, 0.5, 1.7))
    theirs = trimesh.creation.box(extents=(0.8, 0.5, 1.7))
    assert np.array_equal(ours.vertices, theirs.vertices)
    assert np.array_equal(ours.faces, theirs.faces)
    assert ours.vertices.dtype == np.float64 and ours.faces.dtype == np.int64


@pytest.mark.parametrize("seed", range(5))
def test_a_transform_gives_trimesh_bits(seed):
    rng = np.random.default_rng(seed)
    mesh = Mesh.box(rng.uniform(0.1, 2.0, 3)).translated(rng.uniform(-1, 1, 3))
    matrix = pose_matrix(tuple(rng.uniform(-5, 5, 3)), float(rng.uniform(-np.pi, np.pi)))
    theirs = _trimesh_of(mesh)
    theirs.apply_transform(matrix)
    moved = mesh.transformed(matrix)
    assert np.array_equal(moved.vertices, theirs.vertices)
    assert np.array_equal(moved.faces, theirs.faces)
    assert np.array_equal(moved.triangles, theirs.triangles)


def test_a_mirror_flips_the_faces_as_trimesh_does():
    mesh = Mesh.box((1.0, 2.0, 3.0)).translated((0.5, 0.0, 0.0))
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    theirs = _trimesh_of(mesh)
    theirs.apply_transform(mirror)
    moved = mesh.transformed(mirror)
    assert np.array_equal(moved.vertices, theirs.vertices)
    assert np.array_equal(moved.faces, theirs.faces)
    assert not np.array_equal(moved.faces, mesh.faces)


def test_the_identity_leaves_the_mesh_alone():
    mesh = Mesh.box((1.0, 1.0, 1.0))
    assert mesh.transformed(np.eye(4)) is mesh
    assert mesh.translated((0.0, 0.0, 0.0)) is mesh


def test_bad_arrays_are_refused():
    with pytest.raises(ValueError, match=r"\(V, 3\) vertices"):
        Mesh.of(np.zeros((4, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="4×4"):
        Mesh.box((1.0, 1.0, 1.0)).transformed(np.eye(3))
    with pytest.raises(ValueError, match="extents"):
        Mesh.box((1.0, 1.0))


def test_the_shared_unit_box_cannot_be_changed_through_a_mesh():
    mesh = Mesh.box((1.0, 1.0, 1.0))
    with pytest.raises(ValueError):
        mesh.faces[0, 0] = 5
