"""Habitat ObjectNav-v1 export/import: round trip of the shipped val split, frame
conversion checked by hand, file structure, malformed input and the command line."""

from __future__ import annotations

import copy
import gzip
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from helpers import delete_at, set_at

from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES
from objnav_env.pipelines.habitat import main
from objnav_env.scene.dataset.episodes import Episode, EpisodeSet, Goal, load_episodes
from objnav_env.scene.dataset.habitat import (
    export_habitat,
    import_habitat,
    quaternion_to_yaw,
    scene_name,
    yaw_to_quaternion,
)
from objnav_env.scene.dataset.library import dataset_dir, load_split
from objnav_env.scene.spec import SceneError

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
    return export_habitat(val, tmp_path_factory.mktemp("habitat"))


# --------------------------------------------------------------------------- round trip
def test_round_trip_of_the_val_split(val, exported):
    back = import_habitat(exported[0])
    assert back.split == "val"
    assert [e.episode_id for e in back.episodes] == [e.episode_id for e in val.episodes]
    for ours, theirs in zip(val.episodes, back.episodes):
        assert (theirs.scene, theirs.target, theirs.goal_ids) == (ours.scene, ours.target, ours.goal_ids)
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
        Episode(f"tiny_{i}", "tiny", (1.0, 2.0), yaw, "chair", (5,), 2.5, 2.0) for i, yaw in enumerate(yaws)
    )
    return EpisodeSet("val", {"tiny": {"chair": (goal,)}}, episodes)


def test_frame_conversion_by_hand(tmp_path):
    export_habitat(_tiny(), tmp_path)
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
    goal = content["goals_by_category"]["tiny.json_chair"][0]
    assert goal["position"] == [3.0, 0.5, -4.0]
    south, west = goal["view_points"]
    assert south["agent_state"]["position"] == [3.0, 0.0, -2.0]
    assert west["agent_state"]["position"] == [1.0, 0.0, -4.0]
    # each view point faces the goal: habitat direction goal - view point, horizontal
    assert _rotate(south["agent_state"]["rotation"], forward) == pytest.approx((0, 0, -1), abs=1e-6)
    assert _rotate(west["agent_state"]["rotation"], forward) == pytest.approx((1, 0, 0), abs=1e-6)
    assert south["iou"] == west["iou"] == 1.0


def test_quaternion_helpers():
    assert yaw_to_quaternion(math.pi / 2) == [0.0, 0.0, 0.0, 1.0]  # facing +y ours = habitat's identity
    for yaw in (-3.1, -1.0, 0.0, 0.7, 2.0, 3.14):
        assert _angle_gap(quaternion_to_yaw(yaw_to_quaternion(yaw)), yaw) < 1e-5
        q = yaw_to_quaternion(yaw)
        assert _angle_gap(quaternion_to_yaw([-c for c in q]), yaw) < 1e-5  # -q is the same rotation
    assert -math.pi <= quaternion_to_yaw(yaw_to_quaternion(math.pi)) < math.pi
    assert scene_name("hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb") == "TEEsavR23oF"
    assert scene_name("objnav_env/val/val_003.json") == "val_003"


# --------------------------------------------------------------------------- structure
def test_file_structure_and_determinism(val, exported, tmp_path):
    split_path, *contents = exported
    assert split_path == split_path.parent / "val.json.gz"
    assert all(p.parent == split_path.parent / "content" for p in contents)
    assert sorted(p.name for p in contents) == [f"{s}.json.gz" for s in val.scenes]
    maps = {
        "category_to_task_category_id": {c: TARGET_CATEGORIES.index(c) for c in TARGET_CATEGORIES},
        "category_to_scene_annotation_category_id": {c: CATEGORIES.index(c) for c in TARGET_CATEGORIES},
    }
    assert split_path.read_bytes()[:2] == b"\x1f\x8b"
    assert _read(split_path) == {"episodes": [], **maps}
    count = 0
    for path in contents:
        scene = path.name[: -len(".json.gz")]
        doc = _read(path)
        assert set(doc) == {"goals_by_category", "episodes", *maps}
        assert {k: doc[k] for k in maps} == maps
        assert set(doc["goals_by_category"]) == {f"{scene}.json_{c}" for c in val.goals[scene]}
        for goals in doc["goals_by_category"].values():
            for goal in goals:
                assert set(goal) == {
                    "position", "radius", "object_id", "object_name", "object_name_id",
                    "object_category", "room_id", "room_name", "view_points",
                }
                assert all(set(v) == {"agent_state", "iou"} for v in goal["view_points"])
        for episode in doc["episodes"]:
            assert set(episode) == {
                "episode_id", "scene_id", "start_position", "start_rotation", "info", "goals",
                "start_room", "shortest_paths", "object_category",
            }
            assert episode["scene_id"] == f"objnav_env/val/{scene}.json"
            key = f"{Path(episode['scene_id']).name}_{episode['object_category']}"  # habitat's goals key
            ids = [g["object_id"] for g in doc["goals_by_category"][key]]
            assert episode["info"]["closest_goal_object_id"] in ids
            assert episode["goals"] == []
            count += 1
    assert count == len(val.episodes)
    again = export_habitat(val, tmp_path)
    assert [p.relative_to(tmp_path) for p in again] == [p.relative_to(split_path.parent.parent) for p in exported]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(again, exported))


# --------------------------------------------------------------------------- malformed input
def _valid() -> Doc:
    """A split file with its episodes inline: the tiny set's content plus the category maps."""
    goal = {
        "position": [3.0, 0.5, -4.0], "radius": None, "object_id": 5, "object_name": "chair_5",
        "object_name_id": None, "object_category": "chair", "room_id": None, "room_name": None,
        "view_points": [{"agent_state": {"position": [3.0, 0.0, -2.0], "rotation": [0, 0, 0, 1]}, "iou": 1.0}],
    }

    def episode(index: int) -> Doc:
        return {
            "episode_id": str(index), "scene_id": "objnav_env/val/tiny.json",
            "start_position": [1.0, 0.0, -2.0], "start_rotation": [0.0, 0.0, 0.0, 1.0],
            "info": {"geodesic_distance": 2.5, "euclidean_distance": 2.0, "closest_goal_object_id": 5},
            "goals": [], "start_room": None, "shortest_paths": None, "object_category": "chair",
        }

    return {"goals_by_category": {"tiny.json_chair": [goal]}, "episodes": [episode(0), episode(1)]}


def _rename_goals(doc: Doc) -> None:
    doc["goals_by_category"]["tiny.json_cushion"] = doc["goals_by_category"].pop("tiny.json_chair")


_set, _delete = set_at, delete_at
GOAL = ("goals_by_category", "tiny.json_chair", 0)
BAD = {
    "missing rotation": (_delete(("episodes", 0, "start_rotation")), "episodes[0].start_rotation"),
    "position not an array": (_set(("episodes", 1, "start_position"), "here"), "episodes[1].start_position"),
    "NaN coordinate": (_set(("episodes", 0, "start_position", 2), math.nan), "episodes[0].start_position[2]"),
    "unknown category": (_set(("episodes", 0, "object_category"), "cushion"), "episodes[0].object_category"),
    "category without goals": (_set(("episodes", 1, "object_category"), "bed"), "episodes[1].object_category"),
    "tilted rotation": (_set(("episodes", 0, "start_rotation"), [0.2, 0.0, 0.0, 0.98]), "episodes[0].start_rotation"),
    "non-unit rotation": (_set(("episodes", 1, "start_rotation"), [0.0, 0.5, 0.0, 0.5]), "episodes[1].start_rotation"),
    "missing distance": (_delete(("episodes", 0, "info", "geodesic_distance")), "episodes[0].info.geodesic_distance"),
    "negative distance": (_set(("episodes", 0, "info", "euclidean_distance"), -1.0), "episodes[0].info.euclidean_distance"),
    "duplicate episode id": (_set(("episodes", 1, "episode_id"), "0"), "episodes[1].episode_id"),
    "bad view point": (
        _set((*GOAL, "view_points", 0, "agent_state", "position"), [1.0, 2.0]),
        "goals_by_category.tiny.json_chair[0].view_points[0].agent_state.position",
    ),
    "goal category mismatch": (_set((*GOAL, "object_category"), "sofa"), "goals_by_category.tiny.json_chair[0].object_category"),
    "object id a string": (_set((*GOAL, "object_id"), "5"), "goals_by_category.tiny.json_chair[0].object_id"),
    "unknown goals category": (_rename_goals, "goals_by_category.tiny.json_cushion"),
    "missing goals": (_delete(("goals_by_category",)), "goals_by_category"),
    "missing episodes": (_delete(("episodes",)), "episodes"),
    "closest goal not a goal": (_set(("episodes", 0, "info", "closest_goal_object_id"), 9), "episodes[0].info.closest_goal_object_id"),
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


# --------------------------------------------------------------------------- command line
def test_cli_export_then_import(val, tmp_path, capsys):
    habitat = tmp_path / "habitat"
    assert main(["export", "--split", "val", "--dataset-dir", str(dataset_dir()), "--out", str(habitat)]) == 0
    printed = capsys.readouterr().out
    assert str(habitat / "val" / "val.json.gz") in printed
    ours = tmp_path / "ours"
    assert main(["import", str(habitat / "val" / "val.json.gz"), "--out", str(ours)]) == 0
    printed = capsys.readouterr().out
    assert str(ours / "val" / "episodes.json") in printed and "not copied" in printed
    assert load_episodes(ours / "val" / "episodes.json") == val
    assert main(["import", str(habitat / "val" / "val.json.gz"), "--out", str(ours), "--split", "val_copy"]) == 0
    assert load_episodes(ours / "val_copy" / "episodes.json").split == "val_copy"


def test_cli_runs_as_a_module_and_reports_errors(tmp_path):
    bad = _write_gzip(tmp_path / "val" / "val.json.gz", {"episodes": "none"})
    result = subprocess.run(
        [sys.executable, "-m", "objnav_env.pipelines.habitat", "import", str(bad), "--out", str(tmp_path / "out")],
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
    export_habitat(episodes, tmp_path)
    first = next(iter(sorted(episodes.goals)))
    kept = EpisodeSet("val", {first: episodes.goals[first]}, tuple(e for e in episodes.episodes if e.scene == first))
    export_habitat(kept, tmp_path)
    assert [p.name for p in (tmp_path / "val" / "content").iterdir()] == [f"{first}.json.gz"]
    assert len(import_habitat(tmp_path / "val" / "val.json.gz").episodes) == len(kept.episodes)
