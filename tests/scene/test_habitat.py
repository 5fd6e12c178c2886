"""Habitat ObjectNav-v1 export/import: round trip of the shipped val split, frame
conversion checked by hand, file structure, the exported scene meshes, episode ids that are
unique only within a scene (as habitat-lab writes them), a round trip through habitat-lab
itself (when installed), malformed input and the command line."""

from __future__ import annotations

import copy
import gzip
import json
import math
import shutil
import subprocess
import sys
from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh

from helpers import delete_at, set_at
from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES
from objnav_env.pipelines.habitat import main
from objnav_env.scene.dataset.episodes import (
    Episode,
    EpisodeSet,
    Goal,
    load_episodes,
    save_episodes,
)
from objnav_env.scene.dataset.habitat import (
    category_maps,
    export_habitat,
    export_scene_assets,
    import_habitat,
    quaternion_to_yaw,
    scene_name,
    semantic_color,
    yaw_to_quaternion,
)
from objnav_env.scene.dataset.library import dataset_dir, load_split
from objnav_env.scene.io.scenes import load_scene
from objnav_env.scene.meshes import FLOOR_THICKNESS, scene_parts
from objnav_env.scene.spec import Scene, SceneError

Doc = dict[str, Any]
TOL = 1e-3


def _read(path: Path) -> Doc:
    with gzip.open(path, "rt", encoding="utf-8") as handle:
        return json.load(handle)


def _rotate(q: list[float], v: tuple[float, float, float]) -> tuple[float, float, float]:
    """Rotate v by the unit quaternion q = [x, y, z, w]: v' = v + 2w (u × v) + 2 u × (u × v)."""
    ux, uy, uz, w = q
    vx, vy, vz = v
    tx, ty, tz = 2 * (uy * vz - uz * vy), 2 * (uz * vx - ux * vz), 2 * (ux * vy - uy * vx)
    return (
        vx + w * tx + (uy * tz - uz * ty),
        vy + w * ty + (uz * tx - ux * tz),
        vz + w * tz + (ux * ty - uy * tx),
    )


def _angle_gap(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


@pytest.fixture(scope="module")
def val() -> EpisodeSet:
    return load_split("val")


@pytest.fixture(scope="module")
def exported(val, tmp_path_factory) -> list[Path]:
    """The whole val split's episode files (the meshes: :func:`meshed`)."""
    return export_habitat(val, tmp_path_factory.mktemp("habitat"), meshes=False)


MESHED_SCENES = 2


@pytest.fixture(scope="module")
def meshed(val, tmp_path_factory) -> tuple[EpisodeSet, list[Path]]:
    """The first val scenes exported with their meshes (building a scene's parts is the slow
    part of an export, about 0.3 s each)."""
    names = val.scenes[:MESHED_SCENES]
    subset = EpisodeSet(
        "val", {n: val.goals[n] for n in names}, tuple(e for e in val.episodes if e.scene in names)
    )
    return subset, export_habitat(subset, tmp_path_factory.mktemp("meshed"))


# --------------------------------------------------------------------------- round trip
def test_round_trip_of_the_val_split(val, exported):
    back = import_habitat(exported[0])
    assert back.split == "val"
    assert [e.episode_id for e in back.episodes] == [e.episode_id for e in val.episodes]
    for ours, theirs in zip(val.episodes, back.episodes):
        assert (theirs.scene, theirs.target, theirs.goal_ids) == (
            ours.scene,
            ours.target,
            ours.goal_ids,
        )
        assert theirs.geodesic_distance == pytest.approx(ours.geodesic_distance, abs=TOL)
        assert theirs.euclidean_distance == pytest.approx(ours.euclidean_distance, abs=TOL)
        assert theirs.start_position == pytest.approx(ours.start_position, abs=TOL)
        assert _angle_gap(theirs.start_yaw, ours.start_yaw) <= TOL
    assert set(back.goals) == set(val.goals)
    for scene, by_category in val.goals.items():
        assert set(back.goals[scene]) == set(by_category)
        for category, goals in by_category.items():
            theirs = back.goals[scene][category]
            assert [g.instance_id for g in theirs] == [g.instance_id for g in goals]
            for a, b in zip(goals, theirs):
                assert b.category == a.category
                assert b.position == pytest.approx(a.position, abs=TOL)
                assert len(b.view_points) == len(a.view_points)
                for p, q in zip(a.view_points, b.view_points):
                    assert q == pytest.approx(p, abs=TOL)


# --------------------------------------------------------------------------- frames
def _tiny() -> EpisodeSet:
    """One chair at (3, 4), centre 0.5 m up, seen from (3, 2) (south of it) and (1, 4) (west)."""
    goal = Goal(5, "chair", (3.0, 4.0, 0.5), ((3.0, 2.0), (1.0, 4.0)))
    yaws = (0.0, math.pi / 2, -math.pi / 2, 3.0)
    episodes = tuple(
        Episode(f"tiny_{i}", "tiny", (1.0, 2.0), yaw, "chair", (5,), 2.5, 2.0)
        for i, yaw in enumerate(yaws)
    )
    return EpisodeSet("val", {"tiny": {"chair": (goal,)}}, episodes)


def test_frame_conversion_by_hand(tmp_path):
    export_habitat(_tiny(), tmp_path, meshes=False)  # "tiny" has no scene file
    content = _read(tmp_path / "val" / "content" / "tiny.json.gz")
    episodes = content["episodes"]
    forward = (0.0, 0.0, -1.0)
    # yaw 0 faces our +x = habitat +x; yaw pi/2 faces our +y = habitat -z; -pi/2 faces habitat +z
    assert _rotate(episodes[0]["start_rotation"], forward) == pytest.approx((1, 0, 0), abs=1e-6)
    assert _rotate(episodes[1]["start_rotation"], forward) == pytest.approx((0, 0, -1), abs=1e-6)
    assert _rotate(episodes[2]["start_rotation"], forward) == pytest.approx((0, 0, 1), abs=1e-6)
    assert _rotate(episodes[3]["start_rotation"], forward) == pytest.approx(
        (math.cos(3.0), 0, -math.sin(3.0)), abs=1e-6
    )
    for episode in episodes:
        q = episode["start_rotation"]
        assert q[0] == q[2] == 0.0 and math.hypot(q[1], q[3]) == pytest.approx(1.0, abs=1e-6)
        assert episode["start_position"] == [1.0, 0.0, -2.0]  # on the floor, habitat y = 0
        assert episode["info"]["closest_goal_object_id"] == 5
    assert episodes[0]["scene_id"] == "objnav_env/val/tiny/tiny.glb"
    goal = content["goals_by_category"]["tiny.glb_chair"][0]
    assert goal["position"] == [3.0, 0.5, -4.0]
    south, west = goal["view_points"]
    assert south["agent_state"]["position"] == [3.0, 0.0, -2.0]
    assert west["agent_state"]["position"] == [1.0, 0.0, -4.0]
    # each view point faces the goal: habitat direction goal - view point, horizontal
    assert _rotate(south["agent_state"]["rotation"], forward) == pytest.approx((0, 0, -1), abs=1e-6)
    assert _rotate(west["agent_state"]["rotation"], forward) == pytest.approx((1, 0, 0), abs=1e-6)
    assert south["iou"] == west["iou"] == 1.0


def test_quaternion_helpers():
    assert yaw_to_quaternion(math.pi / 2) == [
        0.0,
        0.0,
        0.0,
        1.0,
    ]  # facing +y ours = habitat's identity
    for yaw in (-3.1, -1.0, 0.0, 0.7, 2.0, 3.14):
        assert _angle_gap(quaternion_to_yaw(yaw_to_quaternion(yaw)), yaw) < 1e-5
        q = yaw_to_quaternion(yaw)
        assert _angle_gap(quaternion_to_yaw([-c for c in q]), yaw) < 1e-5  # -q is the same rotation
    assert -math.pi <= quaternion_to_yaw(yaw_to_quaternion(math.pi)) < math.pi
    assert scene_name("hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb") == "TEEsavR23oF"
    assert scene_name("objnav_env/val/val_003.json") == "val_003"


# --------------------------------------------------------------------------- structure
def test_file_structure_and_determinism(val, exported, tmp_path):
    split_path = exported[0]
    contents = exported[1 : 1 + len(val.goals)]
    assert split_path == split_path.parent / "val.json.gz"
    assert all(p.parent == split_path.parent / "content" for p in contents)
    assert sorted(p.name for p in contents) == [f"{s}.json.gz" for s in val.scenes]
    maps = {
        "category_to_task_category_id": {c: TARGET_CATEGORIES.index(c) for c in TARGET_CATEGORIES},
        "category_to_scene_annotation_category_id": {
            c: CATEGORIES.index(c) for c in TARGET_CATEGORIES
        },
    }
    assert split_path.read_bytes()[:2] == b"\x1f\x8b"
    assert _read(split_path) == {"episodes": [], **maps}
    count = 0
    for path in contents:
        scene = path.name[: -len(".json.gz")]
        doc = _read(path)
        assert set(doc) == {"goals_by_category", "episodes", *maps}
        assert {k: doc[k] for k in maps} == maps
        assert set(doc["goals_by_category"]) == {f"{scene}.glb_{c}" for c in val.goals[scene]}
        for goals in doc["goals_by_category"].values():
            for goal in goals:
                assert set(goal) == {
                    "position",
                    "radius",
                    "object_id",
                    "object_name",
                    "object_name_id",
                    "object_category",
                    "room_id",
                    "room_name",
                    "view_points",
                }
                assert all(set(v) == {"agent_state", "iou"} for v in goal["view_points"])
        for episode in doc["episodes"]:
            assert set(episode) == {
                "episode_id",
                "scene_id",
                "start_position",
                "start_rotation",
                "info",
                "goals",
                "start_room",
                "shortest_paths",
                "object_category",
            }
            assert episode["scene_id"] == f"objnav_env/val/{scene}/{scene}.glb"
            key = f"{Path(episode['scene_id']).name}_{episode['object_category']}"  # habitat's goals key
            ids = [g["object_id"] for g in doc["goals_by_category"][key]]
            assert episode["info"]["closest_goal_object_id"] in ids
            assert episode["goals"] == []
            count += 1
    assert count == len(val.episodes)
    again = export_habitat(val, tmp_path, meshes=False)  # meshes: test_scene_assets_are_...
    first = exported[: len(again)]
    root = split_path.parent.parent
    assert [p.relative_to(tmp_path) for p in again] == [p.relative_to(root) for p in first]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(again, first))
    assert not (tmp_path / "scene_datasets").exists()


# --------------------------------------------------------------------------- scene meshes
ASSET_SUFFIXES = (".glb", ".semantic.glb", ".semantic.txt", ".stage_config.json")


def _scenes_root(exported: list[Path]) -> Path:
    return exported[0].parent.parent / "scene_datasets"


def _first_scene(val: EpisodeSet) -> tuple[str, Scene]:
    name = val.scenes[0]
    return name, load_scene(dataset_dir() / "val" / f"{name}.json")


def _expected_nodes(scene: Scene) -> dict[str, tuple[str, int]]:
    """Node name -> (category, our instance id): every object, then the floors and the walls
    as one semantic object each, numbered after the largest instance id."""
    top = max(obj.instance_id for obj in scene.objects)
    nodes = {f"{o.category}_{o.instance_id}": (o.category, o.instance_id) for o in scene.objects}
    return {**nodes, f"floor_{top + 1}": ("floor", 0), f"wall_{top + 2}": ("wall", 0)}


def _node_mesh(loaded: trimesh.Scene, node: str) -> trimesh.Trimesh:
    _, geometry = loaded.graph[node]
    return loaded.geometry[geometry]


def test_every_scene_id_resolves_to_an_exported_mesh(meshed):
    val, exported = meshed
    root = _scenes_root(exported)
    contents = exported[1 : 1 + len(val.goals)]
    resolved = set()
    for path in contents:
        for episode in _read(path)["episodes"]:
            mesh = root / episode["scene_id"]  # Habitat joins dataset.scenes_dir and scene_id
            assert mesh.is_file() and mesh.name == f"{mesh.parent.name}.glb"
            resolved.add(mesh)
    assert sorted(p.parent.name for p in resolved) == list(val.scenes)
    assets = exported[1 + len(val.goals) :]
    assert resolved <= set(assets)
    for scene in val.scenes:
        folder = root / "objnav_env" / "val" / scene
        names = sorted(p.name for p in folder.iterdir())
        assert names == sorted(f"{scene}{suffix}" for suffix in ASSET_SUFFIXES)
        stage = json.loads((folder / f"{scene}.stage_config.json").read_text())
        assert stage["render_asset"] == f"{scene}.glb"
        for key in ("render_asset", "semantic_asset", "semantic_descriptor_filename"):
            assert (folder / stage[key]).is_file()
        assert stage["up"] == [0.0, 1.0, 0.0] and stage["front"] == [0.0, 0.0, -1.0]
    config_path = root / "objnav_env" / "objnav_env.scene_dataset_config.json"
    assert assets[-1] == config_path
    assert len(assets) == len(ASSET_SUFFIXES) * len(val.goals) + 1
    (pattern,) = json.loads(config_path.read_text())["stages"]["paths"][".json"]
    assert sorted(p.parent.name for p in config_path.parent.glob(pattern)) == list(val.scenes)


def test_exported_mesh_holds_every_object_with_its_category_in_habitat_frame(meshed):
    val, exported = meshed
    name, scene = _first_scene(val)
    folder = _scenes_root(exported) / "objnav_env" / "val" / name
    loaded = trimesh.load_scene(folder / f"{name}.glb")
    expected = _expected_nodes(scene)
    assert sorted(loaded.graph.nodes_geometry) == sorted(expected)
    categories = Counter()
    for node, (category, instance) in expected.items():
        meta = _node_mesh(loaded, node).metadata
        assert (meta["category"], meta["instance_id"]) == (category, instance)
        assert meta["category_index"] == CATEGORIES.index(category)
        assert meta["semantic_id"] == int(node.rsplit("_", 1)[1])
        categories[meta["category"]] += 1
    structure = Counter({"floor": 1, "wall": 1})
    assert categories == Counter(o.category for o in scene.objects) + structure
    faces = sum(len(p.mesh.faces) for p in scene_parts(scene))
    assert sum(len(g.faces) for g in loaded.geometry.values()) == faces
    # Habitat's frame: y up from the floor slab's underside to the wall tops
    (_, low_y, _), (_, high_y, _) = loaded.bounds
    assert low_y == pytest.approx(-FLOOR_THICKNESS, abs=1e-4)
    assert high_y == pytest.approx(scene.wall_height, abs=1e-4)
    # every goal's centre (as exported, Habitat frame) lies in its object's box
    content = _read(exported[0].parent / "content" / f"{name}.json.gz")
    checked = 0
    for goals in content["goals_by_category"].values():
        for goal in goals:
            low, high = _node_mesh(loaded, f"{goal['object_category']}_{goal['object_id']}").bounds
            centre = np.array(goal["position"])
            assert np.all(centre >= low - 1e-3) and np.all(centre <= high + 1e-3)
            checked += 1
    assert checked == sum(len(g) for g in val.goals[name].values())


def test_semantic_descriptor_matches_the_semantic_mesh(meshed):
    val, exported = meshed
    name, scene = _first_scene(val)
    folder = _scenes_root(exported) / "objnav_env" / "val" / name
    header, *lines = (folder / f"{name}.semantic.txt").read_text().splitlines()
    assert header == "HM3D Semantic Annotations"
    expected = _expected_nodes(scene)
    rooms = {obj.instance_id: obj.room for obj in scene.objects}
    semantic = trimesh.load_scene(folder / f"{name}.semantic.glb")
    assert sorted(semantic.graph.nodes_geometry) == sorted(expected)
    colors = set()
    for line in lines:
        semantic_id, color, quoted, region = line.split(",")
        category = quoted.strip('"')
        assert quoted == f'"{category}"' and len(color) == 6
        node = f"{category}_{semantic_id}"
        _, instance = expected[node]
        room = rooms.get(instance)
        assert int(region) == (room if room is not None else -1)
        rgb = [int(color[i : i + 2], 16) for i in (0, 2, 4)]
        assert rgb != [0, 0, 0]
        assert np.all(_node_mesh(semantic, node).visual.vertex_colors[:, :3] == rgb)
        colors.add(color)
    assert len(lines) == len(expected) == len(colors)  # one line and one distinct colour per object


def test_our_loader_reads_the_exported_mesh_back(meshed):
    val, exported = meshed
    name, scene = _first_scene(val)
    back = load_scene(_scenes_root(exported) / "objnav_env" / "val" / name / f"{name}.glb", up="y")
    assert Counter(o.category for o in back.objects) == (
        Counter(o.category for o in scene.objects) + Counter({"floor": 1, "wall": 1})
    )
    by_node = {o.mesh.node: o for o in back.objects}
    vertices: dict[int, list[np.ndarray]] = {}
    for part in scene_parts(scene):
        vertices.setdefault(part.instance_id, []).append(part.mesh.vertices)
    for obj in scene.objects:
        # the loader puts an object's origin at the bottom centre of its world bounding box
        points = np.concatenate(vertices[obj.instance_id])
        (xmin, ymin, zmin), (xmax, ymax, _) = points.min(axis=0), points.max(axis=0)
        again = by_node[f"{obj.category}_{obj.instance_id}"]
        bottom_centre = ((xmin + xmax) / 2, (ymin + ymax) / 2, zmin)
        assert again.position == pytest.approx(bottom_centre, abs=1e-3)


def test_scene_assets_are_deterministic_and_named_as_asked(val, tmp_path):
    _, scene = _first_scene(val)
    first = export_scene_assets(scene, tmp_path / "a", "flat")
    second = export_scene_assets(scene, tmp_path / "b", "flat")
    assert [p.name for p in first] == [f"flat{s}" for s in ASSET_SUFFIXES]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(first, second))


def test_export_refuses_goals_its_scene_lacks_before_writing(val, tmp_path):
    name = sorted(val.goals)[0]
    category, goals = next(iter(val.goals[name].items()))
    ghost = Goal(999, category, goals[0].position, goals[0].view_points)
    broken = EpisodeSet("val", {name: {**val.goals[name], category: (*goals, ghost)}}, ())
    with pytest.raises(ValueError, match=r"no object\(s\) \[999\]"):
        export_habitat(broken, tmp_path)
    assert not any(tmp_path.iterdir())


def test_semantic_colors_are_distinct_and_never_black():
    colors = {semantic_color(i) for i in range(1, 5000)}
    assert len(colors) == 4999 and (0, 0, 0) not in colors


# --------------------------------------------------------------------------- malformed input
def _valid() -> Doc:
    """A split file with its episodes inline: the tiny set's content plus the category maps."""
    goal = {
        "position": [3.0, 0.5, -4.0],
        "radius": None,
        "object_id": 5,
        "object_name": "chair_5",
        "object_name_id": None,
        "object_category": "chair",
        "room_id": None,
        "room_name": None,
        "view_points": [
            {"agent_state": {"position": [3.0, 0.0, -2.0], "rotation": [0, 0, 0, 1]}, "iou": 1.0}
        ],
    }

    def episode(index: int) -> Doc:
        return {
            "episode_id": str(index),
            "scene_id": "objnav_env/val/tiny.json",
            "start_position": [1.0, 0.0, -2.0],
            "start_rotation": [0.0, 0.0, 0.0, 1.0],
            "info": {
                "geodesic_distance": 2.5,
                "euclidean_distance": 2.0,
                "closest_goal_object_id": 5,
            },
            "goals": [],
            "start_room": None,
            "shortest_paths": None,
            "object_category": "chair",
        }

    return {"goals_by_category": {"tiny.json_chair": [goal]}, "episodes": [episode(0), episode(1)]}


def _rename_goals(doc: Doc) -> None:
    doc["goals_by_category"]["tiny.json_cushion"] = doc["goals_by_category"].pop("tiny.json_chair")


_set, _delete = set_at, delete_at
GOAL = ("goals_by_category", "tiny.json_chair", 0)
BAD = {
    "missing rotation": (_delete(("episodes", 0, "start_rotation")), "episodes[0].start_rotation"),
    "position not an array": (
        _set(("episodes", 1, "start_position"), "here"),
        "episodes[1].start_position",
    ),
    "NaN coordinate": (
        _set(("episodes", 0, "start_position", 2), math.nan),
        "episodes[0].start_position[2]",
    ),
    "unknown category": (
        _set(("episodes", 0, "object_category"), "cushion"),
        "episodes[0].object_category",
    ),
    "category without goals": (
        _set(("episodes", 1, "object_category"), "bed"),
        "episodes[1].object_category",
    ),
    "tilted rotation": (
        _set(("episodes", 0, "start_rotation"), [0.2, 0.0, 0.0, 0.98]),
        "episodes[0].start_rotation",
    ),
    "non-unit rotation": (
        _set(("episodes", 1, "start_rotation"), [0.0, 0.5, 0.0, 0.5]),
        "episodes[1].start_rotation",
    ),
    "missing distance": (
        _delete(("episodes", 0, "info", "geodesic_distance")),
        "episodes[0].info.geodesic_distance",
    ),
    "negative distance": (
        _set(("episodes", 0, "info", "euclidean_distance"), -1.0),
        "episodes[0].info.euclidean_distance",
    ),
    "duplicate episode id": (_set(("episodes", 1, "episode_id"), "0"), "episodes[1].episode_id"),
    "bad view point": (
        _set((*GOAL, "view_points", 0, "agent_state", "position"), [1.0, 2.0]),
        "goals_by_category.tiny.json_chair[0].view_points[0].agent_state.position",
    ),
    "goal category mismatch": (
        _set((*GOAL, "object_category"), "sofa"),
        "goals_by_category.tiny.json_chair[0].object_category",
    ),
    "object id a string": (
        _set((*GOAL, "object_id"), "5"),
        "goals_by_category.tiny.json_chair[0].object_id",
    ),
    "unknown goals category": (_rename_goals, "goals_by_category.tiny.json_cushion"),
    "missing goals": (_delete(("goals_by_category",)), "goals_by_category"),
    "missing episodes": (_delete(("episodes",)), "episodes"),
    "closest goal not a goal": (
        _set(("episodes", 0, "info", "closest_goal_object_id"), 9),
        "episodes[0].info.closest_goal_object_id",
    ),
}


def _write_gzip(path: Path, doc: Any) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gzip.compress(json.dumps(doc).encode()))  # json.dumps writes NaN as NaN
    return path


def test_the_valid_document_imports(tmp_path):
    back = import_habitat(_write_gzip(tmp_path / "val" / "val.json.gz", _valid()), split="mine")
    assert back.split == "mine"
    assert [e.episode_id for e in back.episodes] == ["0", "1"]
    assert back.episodes[0].start_position == (1.0, 2.0)
    assert back.episodes[0].start_yaw == pytest.approx(math.pi / 2)
    assert back.goals == {"tiny": {"chair": (Goal(5, "chair", (3.0, 4.0, 0.5), ((3.0, 2.0),)),)}}


@pytest.mark.parametrize("case", sorted(BAD))
def test_malformed_input_names_the_field(tmp_path, case):
    mutate, field = BAD[case]
    doc = copy.deepcopy(_valid())
    mutate(doc)
    path = _write_gzip(tmp_path / "val" / "val.json.gz", doc)
    with pytest.raises(SceneError) as caught:
        import_habitat(path)
    assert caught.value.field == field
    assert caught.value.path == str(path)


def test_errors_in_content_files_name_the_content_file(tmp_path):
    split = _write_gzip(tmp_path / "val" / "val.json.gz", {"episodes": []})
    doc = _valid()
    doc["episodes"][0]["start_rotation"] = [0.0, 0.0, 0.3, 0.95]
    content = _write_gzip(tmp_path / "val" / "content" / "tiny.json.gz", doc)
    with pytest.raises(SceneError) as caught:
        import_habitat(split)
    assert (caught.value.path, caught.value.field) == (str(content), "episodes[0].start_rotation")
    content.unlink()
    with pytest.raises(SceneError) as caught:
        import_habitat(split)
    assert (caught.value.path, caught.value.field) == (str(split), "episodes")
    split.write_bytes(b"\x1f\x8b not really gzip")
    with pytest.raises(SceneError) as caught:
        import_habitat(split)
    assert caught.value.field == "$"


# --------------------------------------------------------------------------- ids unique per scene
def _scene_doc(scene: str, ids: list[Any]) -> Doc:
    """A habitat-style content file of scene ``scene`` (HM3D-like scene_id) with these ids."""
    doc = copy.deepcopy(_valid())
    basename = f"{scene}.basis.glb"
    doc["goals_by_category"] = {f"{basename}_chair": doc["goals_by_category"]["tiny.json_chair"]}
    template = doc["episodes"][0]
    doc["episodes"] = []
    for index, episode_id in enumerate(ids):
        episode = copy.deepcopy(template)
        episode["episode_id"] = episode_id
        episode["scene_id"] = f"hm3d/val/00800-{scene}/{basename}"
        episode["info"]["geodesic_distance"] = 2.5 + index  # tells the episodes apart
        doc["episodes"].append(episode)
    return {**doc, **category_maps()}


def test_episode_ids_need_only_be_unique_within_a_scene(tmp_path):
    split = _write_gzip(tmp_path / "val" / "val.json.gz", {"episodes": [], **category_maps()})
    content = tmp_path / "val" / "content"
    _write_gzip(content / "alpha.json.gz", _scene_doc("alpha", ["0", "1"]))
    _write_gzip(content / "beta.json.gz", _scene_doc("beta", [0, "1", "2"]))  # an integer id too
    back = import_habitat(split)
    ids = [e.episode_id for e in back.episodes]
    assert ids == ["alpha:0", "alpha:1", "beta:0", "beta:1", "beta:2"]
    assert [e.scene for e in back.episodes] == ["alpha"] * 2 + ["beta"] * 3
    assert [e.geodesic_distance for e in back.episodes] == [2.5, 3.5, 2.5, 3.5, 4.5]
    assert set(back.goals) == {"alpha", "beta"}
    # ids unique over the whole dataset are kept
    _write_gzip(content / "beta.json.gz", _scene_doc("beta", ["2", "3", "4"]))
    assert [e.episode_id for e in import_habitat(split).episodes] == ["0", "1", "2", "3", "4"]
    # within one scene an id must still be unique
    beta = _write_gzip(content / "beta.json.gz", _scene_doc("beta", ["2", "3", "2"]))
    with pytest.raises(SceneError, match="duplicate episode id '2' in scene 'beta'") as caught:
        import_habitat(split)
    assert (caught.value.path, caught.value.field) == (str(beta), "episodes[2].episode_id")


def test_clashing_ids_in_one_inline_file_like_habitat_to_json(tmp_path):
    alpha, beta = _scene_doc("alpha", ["0", "1"]), _scene_doc("beta", ["0"])
    inline = {
        "episodes": alpha["episodes"] + beta["episodes"],
        "goals_by_category": {**alpha["goals_by_category"], **beta["goals_by_category"]},
        **category_maps(),
    }
    back = import_habitat(_write_gzip(tmp_path / "val" / "val.json.gz", inline))
    assert [(e.episode_id, e.scene) for e in back.episodes] == [
        ("alpha:0", "alpha"),
        ("alpha:1", "alpha"),
        ("beta:0", "beta"),
    ]


def _renumbered(val: EpisodeSet) -> list[Episode]:
    """The val episodes as habitat-lab gives them back: content files in scene-name order,
    ids renumbered from 0 within each, then qualified by our importer as ``<scene>:<i>``."""
    expected = []
    for scene in val.scenes:
        in_scene = [e for e in val.episodes if e.scene == scene]
        expected.extend(replace(e, episode_id=f"{scene}:{i}") for i, e in enumerate(in_scene))
    return expected


def _assert_same_episodes(ours: list[Episode], theirs: tuple[Episode, ...]) -> None:
    assert [e.episode_id for e in theirs] == [e.episode_id for e in ours]
    for a, b in zip(ours, theirs):
        assert (b.scene, b.target, b.goal_ids) == (a.scene, a.target, a.goal_ids)
        assert b.start_position == pytest.approx(a.start_position, abs=TOL)
        assert _angle_gap(b.start_yaw, a.start_yaw) <= TOL
        assert b.geodesic_distance == pytest.approx(a.geodesic_distance, abs=TOL)
        assert b.euclidean_distance == pytest.approx(a.euclidean_distance, abs=TOL)


def _assert_same_goals(ours: EpisodeSet, theirs: EpisodeSet) -> None:
    assert set(theirs.goals) == set(ours.goals)
    for scene, by_category in ours.goals.items():
        assert set(theirs.goals[scene]) == set(by_category)
        for category, goals in by_category.items():
            back = theirs.goals[scene][category]
            assert [g.instance_id for g in back] == [g.instance_id for g in goals]
            for a, b in zip(goals, back):
                assert b.position == pytest.approx(a.position, abs=TOL)
                assert len(b.view_points) == len(a.view_points)


def test_a_split_renumbered_as_habitat_lab_writes_it_imports(val, exported, tmp_path):
    """What ``ObjectNavDatasetV1`` does to our export, by hand: load every content file with
    ids renumbered per file, write one file with all episodes and goals inline."""
    episodes, goals = [], {}
    for path in exported[1 : 1 + len(val.goals)]:
        doc = _read(path)
        for index, episode in enumerate(doc["episodes"]):
            episodes.append({**episode, "episode_id": str(index)})
        goals.update(doc["goals_by_category"])
    inline = {"episodes": episodes, "goals_by_category": goals, **category_maps()}
    back = import_habitat(_write_gzip(tmp_path / "val" / "val.json.gz", inline))
    _assert_same_episodes(_renumbered(val), back.episodes)
    _assert_same_goals(val, back)


# --------------------------------------------------------------------------- habitat-lab itself
def test_round_trip_through_habitat_lab(val, tmp_path):
    """Load our export with habitat-lab's ObjectNav-v1 reader, write it back with its
    ``to_json`` and import that with ours (needs habitat-lab >= 0.2.4, OmegaConf configs)."""
    pytest.importorskip("habitat")
    # habitat-lab without a working habitat-sim may fail deeper imports: skip, do not error
    reader = pytest.importorskip("habitat.datasets.object_nav.object_nav_dataset")
    OmegaConf = pytest.importorskip("omegaconf").OmegaConf

    root = tmp_path / "exported"
    export_habitat(val, root)  # with the meshes, which scene_id must name
    scenes_dir = root / "scene_datasets"
    config = OmegaConf.create(
        {
            "type": "ObjectNav-v1",
            "split": "val",
            "data_path": str(root / "{split}" / "{split}.json.gz"),
            "scenes_dir": str(scenes_dir),
            "content_scenes": ["*"],
        }
    )
    dataset = reader.ObjectNavDatasetV1(config)
    assert len(dataset.episodes) == len(val.episodes)
    for episode in dataset.episodes:
        assert Path(episode.scene_id).is_file(), episode.scene_id  # scenes_dir / scene_id
        assert episode.goals, "habitat-lab found the episode's goals by its goals key"
    path = tmp_path / "written" / "val" / "val.json.gz"
    path.parent.mkdir(parents=True)
    path.write_bytes(gzip.compress(dataset.to_json().encode("utf-8")))
    back = import_habitat(path)
    _assert_same_episodes(_renumbered(val), back.episodes)
    _assert_same_goals(val, back)


# --------------------------------------------------------------------------- command line
def test_cli_export_then_import(val, tmp_path, capsys):
    habitat = tmp_path / "habitat"
    data = str(dataset_dir())
    command = ["export", "--split", "val", "--dataset-dir", data, "--out", str(habitat)]
    assert main([*command, "--no-meshes"]) == 0  # the meshes: test_cli_export_writes_the_meshes
    printed = capsys.readouterr().out
    assert str(habitat / "val" / "val.json.gz") in printed
    assert not (habitat / "scene_datasets").exists()
    ours = tmp_path / "ours"
    assert main(["import", str(habitat / "val" / "val.json.gz"), "--out", str(ours)]) == 0
    printed = capsys.readouterr().out
    assert str(ours / "val" / "episodes.json") in printed and "not copied" in printed
    assert load_episodes(ours / "val" / "episodes.json") == val
    assert (
        main(
            [
                "import",
                str(habitat / "val" / "val.json.gz"),
                "--out",
                str(ours),
                "--split",
                "val_copy",
            ]
        )
        == 0
    )
    assert load_episodes(ours / "val_copy" / "episodes.json").split == "val_copy"


def _one_scene_dataset(val: EpisodeSet, root: Path) -> EpisodeSet:
    """A dataset folder holding the first val scene and its episodes only (fast to export)."""
    first = val.scenes[0]
    episodes = tuple(e for e in val.episodes if e.scene == first)
    kept = EpisodeSet("val", {first: val.goals[first]}, episodes)
    (root / "val").mkdir(parents=True)
    shutil.copy(dataset_dir() / "val" / f"{first}.json", root / "val" / f"{first}.json")
    save_episodes(kept, root / "val" / "episodes.json")
    return kept


def test_cli_export_writes_the_meshes(val, tmp_path, capsys):
    kept = _one_scene_dataset(val, tmp_path / "data")
    (scene,) = kept.goals
    out, scenes = tmp_path / "habitat", tmp_path / "elsewhere"
    data = tmp_path / "data"
    command = ["export", "--split", "val", "--dataset-dir", str(data), "--out", str(out)]
    assert main([*command, "--scenes-dir", str(scenes)]) == 0
    printed = capsys.readouterr().out
    mesh = scenes / "objnav_env" / "val" / scene / f"{scene}.glb"
    assert f"wrote {mesh}" in printed and f"scene_id is relative to {scenes}" in printed
    assert (scenes / "objnav_env" / "objnav_env.scene_dataset_config.json").is_file()
    assert not (out / "scene_datasets").exists()
    assert main(["import", str(out / "val" / "val.json.gz"), "--out", str(tmp_path / "ours")]) == 0
    assert load_episodes(tmp_path / "ours" / "val" / "episodes.json") == kept


def test_cli_runs_as_a_module_and_reports_errors(tmp_path):
    bad = _write_gzip(tmp_path / "val" / "val.json.gz", {"episodes": "none"})
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "objnav_env.pipelines.habitat",
            "import",
            str(bad),
            "--out",
            str(tmp_path / "out"),
        ],
        check=False,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 1
    assert f"{bad}: episodes:" in result.stderr
    assert not (tmp_path / "out").exists()


def test_export_removes_content_files_of_scenes_no_longer_exported(tmp_path):
    episodes = load_split("val")
    export_habitat(episodes, tmp_path, meshes=False)
    first = next(iter(sorted(episodes.goals)))
    kept = EpisodeSet(
        "val",
        {first: episodes.goals[first]},
        tuple(e for e in episodes.episodes if e.scene == first),
    )
    export_habitat(kept, tmp_path, meshes=False)
    assert [p.name for p in (tmp_path / "val" / "content").iterdir()] == [f"{first}.json.gz"]
    assert len(import_habitat(tmp_path / "val" / "val.json.gz").episodes) == len(kept.episodes)
