"""Scene files: round trips and strict validation of broken documents."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from helpers import delete_at, rename_at, set_at
from objnav_env.scene.io.scenes import (
    load_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)
from objnav_env.scene.spec import (
    Appearance,
    Doorway,
    Lighting,
    MeshRef,
    ObjectSpec,
    Room,
    Scene,
    SceneError,
    Wall,
)

WHITE = Appearance(color=(0.9, 0.9, 0.85))


def _wall(x0: float, y0: float, x1: float, y1: float) -> Wall:
    return Wall(start=(x0, y0), end=(x1, y1), thickness=0.1, height=2.5, appearance=WHITE)


def _obj(
    iid: int,
    category: str,
    xyz: tuple[float, float, float],
    size: tuple[float, float, float],
    room: int | None,
    yaw: float = 0.0,
    texture: str = "plain",
) -> ObjectSpec:
    return ObjectSpec(
        instance_id=iid,
        category=category,
        position=xyz,
        yaw=yaw,
        size=size,
        mesh=MeshRef(kind="procedural", variant=iid % 3, seed=100 + iid),
        appearance=Appearance(
            color=(0.5, 0.25, 0.125), texture=texture, texture_seed=iid, texture_scale=0.5
        ),
        room=room,
    )


def make_scene() -> Scene:
    """Two rooms side by side (x in [0, 4] and [4.1, 8], y in [0, 3]) with a doorway.

    objects: 0 bed, 1 chair, 2 sofa, 3 table, 4 tv on the table, 5 turned plant, 6 door frame.
    """
    walls = (
        _wall(-0.05, -0.05, 8.05, -0.05),
        _wall(8.05, -0.05, 8.05, 3.05),
        _wall(8.05, 3.05, -0.05, 3.05),
        _wall(-0.05, 3.05, -0.05, -0.05),
        _wall(4.05, 0.0, 4.05, 1.05),
        _wall(4.05, 1.95, 4.05, 3.0),
    )
    objects = (
        _obj(1, "bed", (2.0, 1.5, 0.0), (2.0, 1.6, 0.6), 0, texture="stripes"),
        _obj(2, "chair", (0.5, 0.4, 0.0), (0.5, 0.5, 0.9), 0),
        _obj(3, "sofa", (6.0, 2.5, 0.0), (2.0, 0.9, 0.8), 1, texture="noise"),
        _obj(4, "table", (6.0, 0.5, 0.0), (1.2, 0.6, 0.75), 1, texture="wood"),
        _obj(5, "tv_monitor", (6.0, 0.5, 0.75), (0.8, 0.1, 0.5), 1),
        _obj(6, "plant", (7.5, 1.5, 0.0), (0.4, 0.4, 1.0), 1, yaw=0.7),
        _obj(7, "door_frame", (4.05, 1.5, 0.0), (0.1, 1.0, 2.1), None),
    )
    return Scene(
        name="two_rooms",
        seed=7,
        wall_height=2.5,
        rooms=(
            Room("bedroom", (0.0, 0.0, 4.0, 3.0), Appearance((0.6, 0.5, 0.4), "wood", 3, 0.8)),
            Room("living_room", (4.1, 0.0, 8.0, 3.0), Appearance((0.7, 0.7, 0.7), "tiles", 4, 0.5)),
        ),
        walls=walls,
        doorways=(Doorway(rooms=(0, 1), center=(4.05, 1.5), width=0.9, axis="y"),),
        objects=objects,
        lighting=Lighting(
            direction=(0.5, 0.25, 1.0),
            color=(1.0, 0.95, 0.9),
            ambient=0.5,
            diffuse=0.4,
            specular=0.1,
        ),
    )


@pytest.fixture
def scene() -> Scene:
    return make_scene()


# --------------------------------------------------------------------------- round trips
def test_dict_round_trip(scene: Scene) -> None:
    data = scene_to_dict(scene)
    assert list(data)[:2] == ["format", "version"]
    assert data["format"] == "objnav_env.scene" and data["version"] == 1
    assert scene_from_dict(data) == scene
    # through JSON text as well (tuples become arrays and back)
    assert scene_from_dict(json.loads(json.dumps(data))) == scene


def test_save_load_round_trip(scene: Scene, tmp_path: Path) -> None:
    path = tmp_path / "sub" / "apt.json"
    save_scene(scene, path)
    loaded = load_scene(path)
    assert loaded == scene
    assert loaded.source == str(path)
    text = path.read_text()
    assert "NaN" not in text and text.endswith("\n")
    assert '"position": [2.0, 1.5, 0.0]' in text  # short arrays stay on one line
    save_scene(loaded, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_text() == text  # stable output


def test_save_rounds_floats(scene: Scene, tmp_path: Path) -> None:
    bed = scene.objects[0]
    moved = dataclasses.replace(
        scene, objects=(dataclasses.replace(bed, yaw=0.123456789), *scene.objects[1:])
    )
    save_scene(moved, tmp_path / "r.json")
    assert load_scene(tmp_path / "r.json").objects[0].yaw == 0.1235


def test_save_refuses_invalid_scene(scene: Scene, tmp_path: Path) -> None:
    bad = dataclasses.replace(scene, wall_height=-1.0)
    with pytest.raises(SceneError, match="wall_height"):
        save_scene(bad, tmp_path / "bad.json")
    assert not list(tmp_path.iterdir())


def test_optional_fields_take_defaults(scene: Scene) -> None:
    data = scene_to_dict(scene)
    del data["lighting"]
    for key in ("texture", "texture_seed", "texture_scale"):
        del data["objects"][0]["appearance"][key]
    del data["objects"][0]["room"]
    loaded = scene_from_dict(data)
    assert loaded.lighting == Lighting()
    assert loaded.objects[0].appearance == Appearance(color=(0.5, 0.25, 0.125))
    assert loaded.objects[0].room is None


def test_json_file_mesh_is_resolved_next_to_scene(scene: Scene, tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "bed.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = scene_to_dict(scene)
    data["objects"][0]["mesh"] = {"kind": "file", "path": "meshes/bed.obj"}
    (tmp_path / "apt.json").write_text(json.dumps(data))
    loaded = load_scene(tmp_path / "apt.json")
    assert loaded.objects[0].mesh == MeshRef(kind="file", path="meshes/bed.obj")
    # saving elsewhere rewrites the path relative to the new file
    save_scene(loaded, tmp_path / "out" / "copy.json")
    copied = load_scene(tmp_path / "out" / "copy.json")
    assert copied.objects[0].mesh.path == "../meshes/bed.obj"


# --------------------------------------------------------------------------- broken documents
Doc = dict[str, Any]
_set, _delete, _rename = set_at, delete_at, rename_at


def _on_text(mutate: Callable[[str], str]) -> Callable[[str], str]:
    """Mark a mutation as working on the JSON text rather than on the dict."""
    mutate.on_text = True  # type: ignore[attr-defined]
    return mutate


def _text(old: str, new: str) -> Callable[[str], str]:
    """Text mutation replacing the first ``old`` by ``new``."""

    def mutate(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return _on_text(mutate)


@_on_text
def _truncate(text: str) -> str:
    return text[: len(text) // 2]


def _append_wall_through_bed(doc: Doc) -> None:
    doc["walls"].append(
        {
            "start": [2.0, 0.0],
            "end": [2.0, 1.0],
            "thickness": 0.1,
            "height": 2.5,
            "appearance": {"color": [1.0, 1.0, 1.0]},
        }
    )


def _no_floor(doc: Doc) -> None:
    doc["rooms"] = []
    doc["doorways"] = []
    for obj in doc["objects"]:
        obj["room"] = None


# (case id, mutation of the dict or of the JSON text, expected SceneError.field)
BROKEN: list[tuple[str, Callable[..., Any], str]] = [
    ("truncated_json", _truncate, "$"),
    ("not_json", _on_text(lambda text: "scene: yes\n"), "$"),
    ("top_level_array", _on_text(lambda text: "[" + text + "]"), "$"),
    ("wrong_format", _set("format", "objnav_env.episodes"), "format"),
    ("missing_format", _delete("format"), "format"),
    ("format_as_list", _set("format", ["objnav_env.scene"]), "format"),  # found by fuzzing
    ("bad_version", _set("version", 2), "version"),
    ("version_as_string", _set("version", "1"), "version"),
    ("missing_name", _delete("name"), "name"),
    ("empty_name", _set("name", " "), "name"),
    ("missing_walls", _delete("walls"), "walls"),
    ("missing_size", _delete("objects.0.size"), "objects[0].size"),
    ("unknown_field_typo", _rename("objects.1.size", "szie"), "objects[1].szie"),
    ("unknown_top_field", _set("author", "me"), "author"),
    ("bool_as_number", _set("wall_height", True), "wall_height"),
    ("string_as_number", _set("objects.0.position.0", "1.0"), "objects[0].position[0]"),
    ("float_seed", _set("seed", 7.0), "seed"),
    ("float_instance_id", _set("objects.0.instance_id", 1.0), "objects[0].instance_id"),
    ("nan", _set("objects.2.yaw", math.nan), "objects[2].yaw"),
    ("infinity", _set("rooms.0.bounds.2", math.inf), "rooms[0].bounds[2]"),
    ("overflowing_number", _text('"wall_height": 2.5', '"wall_height": 1e999'), "wall_height"),
    ("duplicate_key", _text('"seed": 7', '"seed": 7, "seed": 8'), "seed"),
    (
        "duplicate_nested_key",
        _text('"texture": "stripes"', '"texture": "stripes", "texture": "wood"'),
        "objects[0].appearance.texture",
    ),
    ("vector_too_short", _set("objects.0.position", [1.0, 2.0]), "objects[0].position"),
    ("negative_size", _set("objects.1.size.0", -0.5), "objects[1].size[0]"),
    ("zero_size_procedural", _set("objects.1.size.2", 0.0), "objects[1].size"),
    (
        "colour_out_of_range",
        _set("objects.3.appearance.color.1", 1.5),
        "objects[3].appearance.color[1]",
    ),
    ("negative_colour", _set("walls.2.appearance.color.0", -0.1), "walls[2].appearance.color[0]"),
    ("ambient_out_of_range", _set("lighting.ambient", 1.5), "lighting.ambient"),
    ("zero_light_direction", _set("lighting.direction", [0, 0, 0]), "lighting.direction"),
    ("zero_thickness", _set("walls.0.thickness", 0.0), "walls[0].thickness"),
    ("zero_length_wall", _set("walls.1.end", [8.05, -0.05]), "walls[1].end"),
    ("negative_wall_height", _set("wall_height", -1.0), "wall_height"),
    ("bad_texture_scale", _set("rooms.1.floor.texture_scale", 0), "rooms[1].floor.texture_scale"),
    ("unknown_category", _set("objects.0.category", "chiar"), "objects[0].category"),
    ("void_category", _set("objects.0.category", "void"), "objects[0].category"),
    ("unknown_room_type", _set("rooms.1.room_type", "garage"), "rooms[1].room_type"),
    ("unknown_texture", _set("rooms.0.floor.texture", "marble"), "rooms[0].floor.texture"),
    ("unknown_mesh_kind", _set("objects.0.mesh.kind", "urdf"), "objects[0].mesh.kind"),
    ("inverted_bounds", _set("rooms.0.bounds", [4.0, 0.0, 0.0, 3.0]), "rooms[0].bounds"),
    ("rooms_not_array", _set("rooms", {"bedroom": 1}), "rooms"),
    ("object_not_object", _set("objects.0", 3), "objects[0]"),
    ("duplicate_instance_id", _set("objects.2.instance_id", 1), "objects[2].instance_id"),
    ("zero_instance_id", _set("objects.0.instance_id", 0), "objects[0].instance_id"),
    ("room_index_out_of_range", _set("objects.0.room", 2), "objects[0].room"),
    ("doorway_room_out_of_range", _set("doorways.0.rooms", [0, 5]), "doorways[0].rooms[1]"),
    ("doorway_same_room", _set("doorways.0.rooms", [1, 1]), "doorways[0].rooms"),
    ("doorway_bad_axis", _set("doorways.0.axis", "z"), "doorways[0].axis"),
    (
        "object_outside_apartment",
        _set("objects.5.position", [8.3, 1.5, 0.0]),
        "objects[5].position",
    ),
    ("object_in_doorway_gap", _set("objects.1.position", [4.05, 2.5, 0.0]), "objects[1].position"),
    ("overlapping_objects", _set("objects.1.position", [2.5, 1.2, 0.0]), "objects[1]"),
    ("object_in_wall", _append_wall_through_bed, "objects[0]"),
    (
        "missing_mesh_file",
        _set("objects.0.mesh", {"kind": "file", "path": "missing.glb"}),
        "objects[0].mesh.path",
    ),
    ("file_mesh_without_path", _set("objects.0.mesh", {"kind": "file"}), "objects[0].mesh.path"),
    ("procedural_with_path", _set("objects.0.mesh.path", "bed.obj"), "objects[0].mesh.path"),
    (
        "bad_up_axis",
        _set("objects.0.mesh", {"kind": "file", "path": "a.obj", "up": "x"}),
        "objects[0].mesh.up",
    ),
    ("empty_scene", _set("objects", []), "objects"),
    ("no_rooms_no_floor", _no_floor, "rooms"),
]


@pytest.mark.parametrize(("mutation", "field"), [c[1:] for c in BROKEN], ids=[c[0] for c in BROKEN])
def test_broken_document(
    scene: Scene, tmp_path: Path, mutation: Callable[..., Any], field: str
) -> None:
    doc = copy.deepcopy(scene_to_dict(scene))
    if getattr(mutation, "on_text", False):
        text = mutation(json.dumps(doc, indent=1))
    else:
        mutation(doc)
        text = json.dumps(doc, indent=1)  # NaN/Infinity are written as bare tokens
    path = tmp_path / "broken_apt.json"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    error = info.value
    assert isinstance(error, ValueError)
    assert error.path == str(path)
    assert error.field == field, str(error)
    message = str(error)
    assert "broken_apt.json" in message and f"{field}: " in message


def test_broken_cases_are_many() -> None:
    assert len(BROKEN) >= 25
    assert len({c[0] for c in BROKEN}) == len(BROKEN)


def test_messages_help(scene: Scene, tmp_path: Path) -> None:
    def error_of(mutation: Callable[[Doc], None]) -> str:
        doc = scene_to_dict(scene)
        mutation(doc)
        with pytest.raises(SceneError) as info:
            scene_from_dict(doc, path="apt.json")
        return str(info.value)

    assert "did you mean 'size'" in error_of(_rename("objects.1.size", "szie"))
    assert "did you mean 'chair'" in error_of(_set("objects.0.category", "chiar"))
    assert "version(s) 1" in error_of(_set("version", 9))
    assert "boolean true" in error_of(_set("wall_height", True))
    truncated = tmp_path / "t.json"
    truncated.write_text('{"format": "objnav_env.scene",\n "version": ')
    with pytest.raises(SceneError, match=r"line 2, column \d+"):
        load_scene(truncated)


def test_load_scene_rejects_unknown_files(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="file not found"):
        load_scene(tmp_path / "nope.json")
    (tmp_path / "a.yaml").write_text("x: 1")
    with pytest.raises(SceneError, match="unsupported file type"):
        load_scene(tmp_path / "a.yaml")
    (tmp_path / "b.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SceneError, match="UTF-8"):
        load_scene(tmp_path / "b.json")


def test_numpy_values_are_written_as_plain_numbers(scene: Scene, tmp_path: Path) -> None:
    bed = scene.objects[0]
    numpy_bed = dataclasses.replace(
        bed, instance_id=np.int64(1), position=tuple(np.float32(v) for v in bed.position)
    )
    save_scene(
        dataclasses.replace(scene, seed=np.int64(7), objects=(numpy_bed, *scene.objects[1:])),
        tmp_path / "np.json",
    )
    assert load_scene(tmp_path / "np.json") == scene


def test_schema_example_loads(tmp_path: Path) -> None:
    schema = (Path(__file__).parents[2] / "objnav_env" / "scene" / "SCHEMA.md").read_text()
    example = schema.split("## Example", 1)[1].split("```json", 1)[1].split("```", 1)[0]
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=(45.0, 110.0, 45.0)).export(tmp_path / "meshes" / "ficus.glb")
    (tmp_path / "studio.json").write_text(example)
    scene = load_scene(tmp_path / "studio.json")
    assert [o.category for o in scene.objects] == ["sofa", "plant"]
    assert scene.objects[1].mesh == MeshRef(
        kind="file", path="meshes/ficus.glb", scale=0.01, up="y"
    )
