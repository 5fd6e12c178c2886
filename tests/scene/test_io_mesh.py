"""External mesh scenes: manifests, single glb/obj files and file-backed object meshes."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from objnav_env.scene.io.scenes import load_object_mesh, load_scene, save_scene
from objnav_env.scene.spec import Appearance, MeshRef, SceneError


def _box(
    extents: tuple[float, float, float], center: tuple[float, float, float]
) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(center)
    return box


def _world(scene: Any, obj: Any) -> trimesh.Trimesh:
    """The object's mesh placed by its pose (what downstream mesh building does)."""
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    pose = np.eye(4)
    pose[:2, :2] = [[c, -s], [s, c]]
    pose[:3, 3] = obj.position
    return load_object_mesh(scene, obj).apply_transform(pose)


@pytest.fixture
def apartment(tmp_path: Path) -> Path:
    """Mesh files (obj floor, ply sofa, y-up glb chair, off-centre obj table) and their manifest."""
    _box((8.0, 6.0, 0.02), (4.0, 3.0, -0.01)).export(tmp_path / "floor.obj")
    _box((2.0, 0.9, 0.8), (0.0, 0.0, 0.4)).export(tmp_path / "sofa.ply")
    # authored y up: 0.9 m tall along +y, standing on y = 0
    _box((0.5, 0.9, 0.4), (0.0, 0.45, 0.0)).export(tmp_path / "chair.glb")
    # off-centre in its own file: centre at x = 1
    _box((1.2, 0.6, 0.75), (1.0, 0.0, 0.375)).export(tmp_path / "table.obj")
    manifest = {
        "format": "objnav_env.mesh_scene",
        "version": 1,
        "name": "my_flat",
        "meshes": [
            {"file": "floor.obj", "category": "floor"},
            {
                "file": "sofa.ply",
                "category": "sofa",
                "position": [3.0, 2.0, 0.0],
                "appearance": {"color": [0.2, 0.3, 0.4], "texture": "noise"},
            },
            {"file": "chair.glb", "category": "chair", "position": [6.0, 4.0, 0.0], "up": "y"},
            {
                "file": "table.obj",
                "category": "table",
                "position": [4.0, 3.0, 0.0],
                "yaw": math.pi / 2,
            },
            {"file": "sofa.ply", "category": "sofa", "position": [1.5, 5.0, 0.0], "scale": 0.5},
        ],
    }
    path = tmp_path / "my_flat.json"
    path.write_text(json.dumps(manifest, indent=1))
    return path


def test_manifest_scene(apartment: Path) -> None:
    scene = load_scene(apartment)
    assert scene.name == "my_flat" and scene.rooms == () and scene.walls == ()
    assert scene.wall_height == 2.5 and scene.source == str(apartment)
    floor, sofa, chair, table, small = scene.objects
    assert [o.instance_id for o in scene.objects] == [1, 2, 3, 4, 5]
    assert floor.category == "floor" and floor.mesh == MeshRef(kind="file", path="floor.obj")
    np.testing.assert_allclose(floor.size, (8.0, 6.0, 0.02), atol=1e-6)
    np.testing.assert_allclose(sofa.position, (3.0, 2.0, 0.0), atol=1e-6)
    np.testing.assert_allclose(sofa.size, (2.0, 0.9, 0.8), atol=1e-6)
    assert sofa.appearance == Appearance(color=(0.2, 0.3, 0.4), texture="noise")
    # the y-up chair stands 0.9 m tall along z
    assert chair.mesh.up == "y"
    np.testing.assert_allclose(chair.size, (0.5, 0.4, 0.9), atol=1e-6)
    np.testing.assert_allclose(chair.position, (6.0, 4.0, 0.0), atol=1e-6)
    # the table's file centre (1, 0) turned by 90 degrees lands at (4, 4)
    np.testing.assert_allclose(table.position, (4.0, 4.0, 0.0), atol=1e-6)
    np.testing.assert_allclose(small.size, (1.0, 0.45, 0.4), atol=1e-6)
    assert small.mesh.scale == 0.5


def test_object_meshes_match_their_files(apartment: Path) -> None:
    scene = load_scene(apartment)
    floor, sofa, chair, table, small = scene.objects
    local = load_object_mesh(scene, chair)
    np.testing.assert_allclose(local.bounds, [[-0.25, -0.2, 0.0], [0.25, 0.2, 0.9]], atol=1e-6)
    # placing the local mesh by the object's pose reproduces the manifest's placement
    expected = trimesh.load_mesh(apartment.parent / "table.obj")
    expected.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (0, 0, 1)))
    expected.apply_translation((4.0, 3.0, 0.0))
    np.testing.assert_allclose(_world(scene, table).bounds, expected.bounds, atol=1e-6)
    np.testing.assert_allclose(
        _world(scene, small).bounds, [[1.0, 4.775, 0.0], [2.0, 5.225, 0.4]], atol=1e-6
    )
    # the caller owns the returned mesh
    local.apply_translation((10.0, 0.0, 0.0))
    assert load_object_mesh(scene, chair).bounds[0][0] == pytest.approx(-0.25)
    with pytest.raises(SceneError, match="procedural"):
        load_object_mesh(scene, dataclasses.replace(chair, mesh=MeshRef(kind="procedural")))


def test_manifest_scene_saves_and_loads(apartment: Path, tmp_path: Path) -> None:
    scene = load_scene(apartment)
    out = tmp_path / "saved" / "flat.json"
    save_scene(scene, out)
    again = load_scene(out)
    assert again.objects[1].mesh.path == "../sofa.ply"
    for a, b in zip(scene.objects, again.objects):
        assert (a.category, a.mesh.scale, a.mesh.up) == (b.category, b.mesh.scale, b.mesh.up)
        np.testing.assert_allclose(a.position, b.position, atol=1e-4)
        np.testing.assert_allclose(
            load_object_mesh(scene, a).bounds, load_object_mesh(again, b).bounds
        )


def _edit(path: Path, **changes: Any) -> Path:
    data = json.loads(path.read_text())
    for key, value in changes.items():
        index, _, name = key.partition("__")
        data["meshes"][int(index[1:])][name] = value
    path.write_text(json.dumps(data))
    return path


# (changes to the manifest, expected SceneError.field, words in the message)
BAD_MANIFESTS: list[tuple[dict[str, Any], str, str]] = [
    ({"m1__file": "nope.ply"}, "meshes[1].file", "not found"),
    ({"m0__category": "carpet"}, "meshes[0].category", "known:"),
    ({"m0__category": "table"}, "meshes", "floor"),
    ({"m2__up": "x"}, "meshes[2].up", "up axis"),
    ({"m1__scale": 0}, "meshes[1].scale", "> 0"),
    ({"m1__rotation": 1}, "meshes[1].rotation", "unknown field"),
    ({"m1__room": 0}, "meshes[1].room", "out of range"),
    ({"m1__position": [30.0, 2.0, 0.0]}, "meshes[1].position", "outside"),
    ({"m2__node": "seat"}, "meshes[2].node", "no node 'seat'"),
]


@pytest.mark.parametrize(("changes", "field", "words"), BAD_MANIFESTS)
def test_bad_manifest(apartment: Path, changes: dict[str, Any], field: str, words: str) -> None:
    _edit(apartment, **changes)
    with pytest.raises(SceneError) as info:
        load_scene(apartment)
    assert info.value.field == field and info.value.path == str(apartment)
    assert words in str(info.value) and "my_flat.json" in str(info.value)


def test_corrupt_mesh_file(apartment: Path) -> None:
    (apartment.parent / "chair.glb").write_bytes(b"glTF but not really" * 4)
    with pytest.raises(SceneError) as info:
        load_scene(apartment)
    assert info.value.field == "meshes[2].file"
    assert "chair.glb" in str(info.value) and "cannot read" in str(info.value)


def test_manifest_header_checks(apartment: Path) -> None:
    data = json.loads(apartment.read_text())
    apartment.write_text(json.dumps({**data, "version": 3}))
    with pytest.raises(SceneError, match="version"):
        load_scene(apartment)
    apartment.write_text(json.dumps({**data, "format": "objnav_env.mesh_scnee"}))
    with pytest.raises(SceneError, match="unknown format"):
        load_scene(apartment)


# --------------------------------------------------------------------------- single files
def _named_glb(path: Path, names: dict[str, trimesh.Trimesh]) -> Path:
    scene = trimesh.Scene()
    for name, mesh in names.items():
        scene.add_geometry(mesh, node_name=name, geom_name=f"{name}_mesh")
    scene.export(path)
    return path


def test_single_glb_with_named_nodes(tmp_path: Path) -> None:
    path = _named_glb(
        tmp_path / "flat.glb",
        {
            "floor": _box((6.0, 4.0, 0.02), (3.0, 2.0, -0.01)),
            "Chair_01": _box((0.5, 0.5, 0.9), (1.0, 1.0, 0.45)),
            "chair_02": _box((0.5, 0.5, 0.9), (2.0, 1.0, 0.45)),
            "wall.003": _box((6.0, 0.1, 2.6), (3.0, 4.05, 1.3)),
            "tv_monitor": _box((1.0, 0.1, 0.6), (5.0, 3.5, 1.5)),
        },
    )
    scene = load_scene(path)
    assert scene.name == "flat" and scene.source == str(path)
    by_node = {o.mesh.node: o for o in scene.objects}
    assert {n: o.category for n, o in by_node.items()} == {
        "floor": "floor",
        "Chair_01": "chair",
        "chair_02": "chair",
        "wall.003": "wall",
        "tv_monitor": "tv_monitor",
    }
    assert sorted(o.instance_id for o in scene.objects) == [1, 2, 3, 4, 5]
    assert scene.wall_height == pytest.approx(2.6)
    tv = by_node["tv_monitor"]
    np.testing.assert_allclose(tv.position, (5.0, 3.5, 1.2), atol=1e-6)
    np.testing.assert_allclose(tv.size, (1.0, 0.1, 0.6), atol=1e-6)
    np.testing.assert_allclose(
        _world(scene, tv).bounds, [[4.5, 3.45, 1.2], [5.5, 3.55, 1.8]], atol=1e-6
    )
    assert all(
        o.mesh == MeshRef(kind="file", path="flat.glb", node=o.mesh.node) for o in scene.objects
    )


def test_single_glb_y_up(tmp_path: Path) -> None:
    path = _named_glb(
        tmp_path / "up.glb",
        {
            "floor": _box((6.0, 0.02, 4.0), (0.0, -0.01, 0.0)),
            "sofa": _box((2.0, 0.8, 0.9), (0.0, 0.4, 0.0)),
        },
    )
    scene = load_scene(path, up="y")
    sofa = scene.objects_of("sofa")[0]
    np.testing.assert_allclose(sofa.size, (2.0, 0.9, 0.8), atol=1e-6)
    assert sofa.position[2] == pytest.approx(0.0)


def test_single_glb_unknown_names(tmp_path: Path) -> None:
    path = _named_glb(
        tmp_path / "odd.glb",
        {
            "floor": _box((6.0, 4.0, 0.02), (3.0, 2.0, -0.01)),
            "Cube.001": _box((1.0, 1.0, 1.0), (1.0, 1.0, 0.5)),
        },
    )
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert "odd.glb" in message and "'Cube.001'" in message and "chair" in message


def test_single_glb_without_floor(tmp_path: Path) -> None:
    path = _named_glb(tmp_path / "nofloor.glb", {"sofa": _box((2.0, 1.0, 1.0), (0.0, 0.0, 0.5))})
    with pytest.raises(SceneError, match="floor"):
        load_scene(path)


def test_single_obj_named_by_file(tmp_path: Path) -> None:
    _box((5.0, 5.0, 0.02), (0.0, 0.0, -0.01)).export(tmp_path / "floor_scan.obj")
    scene = load_scene(tmp_path / "floor_scan.obj")
    assert [o.category for o in scene.objects] == ["floor"]
    _box((5.0, 5.0, 0.02), (0.0, 0.0, -0.01)).export(tmp_path / "apartment.ply")
    with pytest.raises(SceneError, match="file name must start with a category"):
        load_scene(tmp_path / "apartment.ply")


def test_corrupt_single_file(tmp_path: Path) -> None:
    (tmp_path / "broken.glb").write_bytes(b"\x00" * 64)
    with pytest.raises(SceneError, match="broken.glb"):
        load_scene(tmp_path / "broken.glb")
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    with pytest.raises(SceneError, match="no triangles"):
        load_scene(tmp_path / "empty.obj")
