"""The workaround for pybullet's leaked references to mesh lists."""

from __future__ import annotations

import sys

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from objnav_env.sim.references import _call_counting, call_releasing_references


@pytest.fixture
def client():
    client = BulletClient(connection_mode=pybullet.DIRECT)
    yield client
    client.disconnect()


def _mesh(n: int = 30) -> dict[str, list]:
    rng = np.random.default_rng(n)
    return {
        "vertices": rng.random((n, 3)).tolist(),
        "indices": list(range(n)),
        "uvs": rng.random((n, 2)).tolist(),
        "normals": rng.random((n, 3)).tolist(),
    }


def _counts(mesh: dict[str, list]) -> list[int]:
    return [
        sys.getrefcount(held)
        for value in mesh.values()
        for held in [value, *value]
        if isinstance(held, list)
    ]


def leaked_references(function, *args, **arguments) -> int:
    """How many references ``function`` keeps to each of its mesh lists (-1 if uneven): the
    probe for checking a new pybullet release."""
    return _call_counting(function, args, arguments)[2]


def test_pybullet_3_2_leaks_two_references_per_mesh_list(client):
    # What the workaround is for; if a pybullet release fixes it, this fails and the module can go.
    mesh = _mesh()
    assert leaked_references(client.createVisualShape, pybullet.GEOM_MESH, **mesh) == 2
    assert (
        leaked_references(
            client.createCollisionShape,
            pybullet.GEOM_MESH,
            vertices=mesh["vertices"],
            indices=mesh["indices"],
        )
        == 2
    )


@pytest.mark.parametrize("function", ["createVisualShape", "createCollisionShape"])
def test_calls_leave_every_reference_count_as_it_was(client, function):
    mesh = _mesh()
    if function == "createCollisionShape":
        mesh = {"vertices": mesh["vertices"], "indices": mesh["indices"]}
    colour = [0.5, 0.5, 0.5, 1.0]
    extra = {"rgbaColor": colour} if function == "createVisualShape" else {}
    before, colour_before = _counts(mesh), sys.getrefcount(colour)
    shape = call_releasing_references(
        getattr(client, function), pybullet.GEOM_MESH, **mesh, **extra
    )
    assert shape >= 0
    assert _counts(mesh) == before
    assert sys.getrefcount(colour) == colour_before  # not a mesh argument: left alone


def test_repeated_rows_are_left_alone(client):
    row = [0.0, 0.0, 0.0]
    vertices = [row, [1.0, 0.0, 0.0], row]
    before = sys.getrefcount(row)
    call_releasing_references(
        client.createVisualShape, pybullet.GEOM_MESH, vertices=vertices, indices=[0, 1, 2]
    )
    assert sys.getrefcount(row) >= before  # never over-released (it leaks instead)
    del vertices
    assert row == [0.0, 0.0, 0.0]


def test_released_lists_are_freed_and_the_shapes_still_render(client):
    import gc
    import weakref

    class Row(list):  # a list subclass, so it can be weakly referenced
        pass

    rows = [Row(v) for v in ([0, 0, 1.0], [1.0, 0, 1.0], [0, 1.0, 1.0])]
    alive = [weakref.ref(r) for r in rows]
    visual = call_releasing_references(
        client.createVisualShape, pybullet.GEOM_MESH, vertices=rows, indices=[0, 1, 2]
    )
    client.createMultiBody(0, -1, visual)
    del rows
    gc.collect()
    assert all(ref() is None for ref in alive)
    width, height, *_ = client.getCameraImage(16, 12)
    assert (width, height) == (16, 12)
