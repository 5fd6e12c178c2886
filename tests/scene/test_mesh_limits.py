"""A mesh manifest or mesh file someone shares stays in its folder and within the mesh caps:
a path (or a symlink, or a glTF buffer ``uri``) that leads out of the manifest's or the glTF's
folder is refused, and so is a file over ``OBJNAV_MAX_MESH_MB``, ``OBJNAV_MAX_MESH_TRIANGLES``,
``OBJNAV_MAX_MESH_NODES`` or a manifest over ``OBJNAV_MAX_MANIFEST_MESHES``, naming the file
and the override. ``BAD_MESH_FILES`` is counted in docs/reliability.md's table."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest
import trimesh

from objnav_env.core.limits import UnsafeInputError
from objnav_env.scene.io.scenes import load_scene


def _box(extents=(1.0, 1.0, 1.0), center=(0.0, 0.0, 0.5)) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(center)
    return box


def _manifest(folder: Path, files: list[str]) -> Path:
    """A manifest in ``folder`` with a floor (``floor.obj``) and a chair per file of ``files``."""
    meshes = [{"file": "floor.obj", "category": "floor"}]
    meshes += [{"file": name, "category": "chair", "position": [2.0, 2.0, 0.0]} for name in files]
    path = folder / "flat.json"
    document = {"format": "objnav_env.mesh_scene", "version": 1, "name": "flat", "meshes": meshes}
    path.write_text(json.dumps(document))
    return path


@pytest.fixture
def flat(tmp_path: Path) -> Path:
    """``tmp_path/flat/`` with a floor and a chair mesh, and ``tmp_path/outside.obj`` beside it."""
    folder = tmp_path / "flat"
    folder.mkdir()
    _box((6.0, 6.0, 0.02), (3.0, 3.0, -0.01)).export(folder / "floor.obj")
    _box().export(folder / "chair.obj")
    _box().export(tmp_path / "outside.obj")
    return folder


def _gltf(folder: Path, uri: str) -> str:
    """``chair.gltf`` in ``folder`` whose first buffer is the external file ``uri`` (its
    content written to ``folder/chair.bin``), the others beside it."""
    files = _box().export(file_type="gltf")
    document = json.loads(files.pop("model.gltf"))
    for name, content in files.items():
        (folder / name).write_bytes(content)
    (folder / "chair.bin").write_bytes(files[document["buffers"][0]["uri"]])
    document["buffers"][0]["uri"] = uri
    (folder / "chair.gltf").write_text(json.dumps(document))
    return "chair.gltf"


def _padded_obj(folder: Path, mib: int) -> str:
    """A box as OBJ after ``mib`` MiB of comment lines (a valid, large file)."""
    path = folder / "big.obj"
    path.write_text(("# padding" + " " * 54 + "\n") * (mib << 14) + _box().export(file_type="obj"))
    return "big.obj"


def _glb_with_nodes(folder: Path, count: int) -> str:
    scene = trimesh.Scene()
    for index in range(count):
        scene.add_geometry(_box(), node_name=f"chair_{index}", geom_name=f"g{index}")
    scene.export(folder / "many.glb")
    return "many.glb"


def _symlinked_file(folder: Path) -> str:
    (folder / "link.obj").symlink_to(folder.parent / "outside.obj")
    return "link.obj"


def _symlinked_folder(folder: Path) -> str:
    (folder / "sub").symlink_to(folder.parent)
    return "sub/outside.obj"


#: (case, maker of the chair's file name given the manifest's folder, env override, message).
BAD_MESH_FILES: tuple[tuple[str, Callable[[Path], str], dict[str, str], str], ...] = (
    ("manifest path up and out", lambda f: "../outside.obj", {}, "outside the document's folder"),
    (
        "manifest absolute path outside",
        lambda f: str(f.parent / "outside.obj"),
        {},
        "outside the document's folder",
    ),
    ("manifest symlink to a file outside", _symlinked_file, {}, "outside the document's folder"),
    (
        "manifest path through a symlinked folder",
        _symlinked_folder,
        {},
        "outside the document's folder",
    ),
    (
        "glTF buffer uri up and out",
        lambda f: _gltf(f, "../chair.bin"),
        {},
        "outside the document's folder",
    ),
    (
        "glTF buffer uri absolute",
        lambda f: _gltf(f, "/etc/passwd"),
        {},
        "outside the document's folder",
    ),
    (
        "manifest over the mesh count",
        lambda f: "chair.obj",
        {"OBJNAV_MAX_MANIFEST_MESHES": "1"},
        "its count of meshes is 2, over 1 meshes (limit OBJNAV_MAX_MANIFEST_MESHES=1",
    ),
    (
        "mesh file over the size cap",
        lambda f: _padded_obj(f, 2),
        {"OBJNAV_MAX_MESH_MB": "1"},
        "big.obj: the file is 2.0 MiB, over 1 MiB (limit OBJNAV_MAX_MESH_MB=1",
    ),
    (
        "obj over the triangle cap",
        lambda f: "chair.obj",
        {"OBJNAV_MAX_MESH_TRIANGLES": "11"},
        "floor.obj: its count of triangles is 12, over 11 triangles",
    ),
    (
        "glb over the node cap",
        lambda f: _glb_with_nodes(f, 3),
        {"OBJNAV_MAX_MESH_NODES": "2"},
        "its count of nodes is 3, over 2 nodes (limit OBJNAV_MAX_MESH_NODES=2",
    ),
    (
        "glb declaring more triangles than the cap",
        lambda f: _glb_with_nodes(f, 2),
        {"OBJNAV_MAX_MESH_TRIANGLES": "20"},
        "the triangles it declares is 24, over 20 triangles",
    ),
)


@pytest.mark.parametrize("case", BAD_MESH_FILES, ids=[case[0] for case in BAD_MESH_FILES])
def test_a_mesh_out_of_bounds_is_refused_naming_the_file_and_the_override(case, flat, monkeypatch):
    _, make, overrides, message = case
    name = make(flat)
    manifest = _manifest(flat, [name])
    for variable, value in overrides.items():
        monkeypatch.setenv(variable, value)
    with pytest.raises(UnsafeInputError) as refusal:
        load_scene(manifest)
    text = str(refusal.value)
    assert message in text and "\n" not in text
    assert str(flat) in text
    if overrides:
        assert "set it higher to read this file" in text


def test_meshes_inside_the_folder_load_symlinks_included(flat):
    """What stays inside loads as before: a relative path, a symlink within the folder, a
    glTF with its buffer beside it, and a path that goes up and comes back in."""
    (flat / "inner.obj").symlink_to(flat / "chair.obj")
    (flat / "meshes").mkdir()
    _box().export(flat / "meshes" / "lamp.obj")
    gltf = _gltf(flat, "chair.bin")
    scene = load_scene(
        _manifest(flat, ["chair.obj", "inner.obj", gltf, "meshes/../chair.obj", "meshes/lamp.obj"])
    )
    assert len(scene.objects) == 6


def test_a_single_mesh_file_over_a_cap_is_refused(flat, monkeypatch):
    path = flat / _glb_with_nodes(flat, 3)
    monkeypatch.setenv("OBJNAV_MAX_MESH_NODES", "2")
    with pytest.raises(UnsafeInputError, match="OBJNAV_MAX_MESH_NODES=2"):
        load_scene(path)
    monkeypatch.setenv("OBJNAV_MAX_MESH_NODES", "3")
    assert not os.environ.get("OBJNAV_MAX_MESH_TRIANGLES")
    with pytest.raises(Exception) as other:  # over no cap now: the scene's own checks speak
        load_scene(path)
    assert not isinstance(other.value, UnsafeInputError)
