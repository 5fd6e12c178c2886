"""Episode files: every malformed or inconsistent file is refused with its path and field,
and the env refuses an episode its scene cannot run before anything changes."""

from __future__ import annotations

import copy
import json
import math
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401
from helpers import delete_at, rename_at, set_at
from objnav_env.pipelines.verify_dataset import main
from objnav_env.scene.dataset.episodes import load_episodes
from objnav_env.scene.dataset.library import dataset_dir
from objnav_env.scene.dataset.verify import check_split
from objnav_env.scene.spec import SceneError

Doc = dict[str, Any]
SCENES = ("val_000", "val_001")
_set, _delete, _rename = set_at, delete_at, rename_at


def _small_dataset() -> Doc:
    """The val episodes of two scenes (episode 0: a sofa search in val_000; the last: val_001)."""
    doc = json.loads((dataset_dir() / "val" / "episodes.json").read_text())
    doc["goals"] = {name: doc["goals"][name] for name in SCENES}
    kept = [e for e in doc["episodes"] if e["scene"] == SCENES[0]][:4]
    kept.append(next(e for e in doc["episodes"] if e["scene"] == SCENES[1]))
    doc["episodes"] = kept
    return doc


@pytest.fixture(scope="module")
def document() -> Doc:
    return _small_dataset()


def _write(root: Path, doc: Doc | str) -> Path:
    folder = root / "val"
    folder.mkdir(parents=True, exist_ok=True)
    for name in SCENES:
        if not (folder / f"{name}.json").exists():
            shutil.copy(dataset_dir() / "val" / f"{name}.json", folder)
    path = folder / "episodes.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


def _text(mutate: Callable[[str], str]) -> Callable[[str], str]:
    mutate.on_text = True  # type: ignore[attr-defined]
    return mutate


def _both(*mutations: Callable[[Doc], None]) -> Callable[[Doc], None]:
    def mutate(doc: Doc) -> None:
        for mutation in mutations:
            mutation(doc)

    return mutate


def _duplicate_first_episode_id(doc: Doc) -> None:
    doc["episodes"][1]["episode_id"] = doc["episodes"][0]["episode_id"]


def _drop_sofa_goals(doc: Doc) -> None:
    del doc["goals"]["val_000"]["sofa"]


# (case id, mutation of the dict or the JSON text, expected SceneError.field)
BROKEN_FILES: list[tuple[str, Callable[..., Any], str]] = [
    ("truncated_json", _text(lambda text: text[: len(text) // 2]), "$"),
    ("not_json", _text(lambda text: "episodes: many"), "$"),
    ("top_level_array", _text(lambda text: f"[{text}]"), "$"),
    ("wrong_format", _set("format", "objnav_env.scene"), "format"),
    ("missing_version", _delete("version"), "version"),
    ("future_version", _set("version", 2), "version"),
    ("missing_split", _delete("split"), "split"),
    ("unknown_top_field", _set("authr", "me"), "authr"),
    ("episodes_not_array", _set("episodes", {"0": 1}), "episodes"),
    ("no_episodes", _set("episodes", []), "episodes"),
    ("episode_not_object", _set("episodes.0", 7), "episodes[0]"),
    ("missing_target", _delete("episodes.0.target"), "episodes[0].target"),
    ("unknown_episode_field", _rename("episodes.1.goal_ids", "goal_id"), "episodes[1].goal_id"),
    (
        "string_coordinate",
        _set("episodes.0.start_position.0", "0.4"),
        "episodes[0].start_position[0]",
    ),
    (
        "three_coordinates",
        _set("episodes.0.start_position", [0.4, 4.8, 0.0]),
        "episodes[0].start_position",
    ),
    ("nan_yaw", _set("episodes.0.start_yaw", math.nan), "episodes[0].start_yaw"),
    (
        "infinite_distance",
        _set("episodes.2.geodesic_distance", math.inf),
        "episodes[2].geodesic_distance",
    ),
    (
        "negative_distance",
        _set("episodes.2.euclidean_distance", -1.0),
        "episodes[2].euclidean_distance",
    ),
    ("bool_yaw", _set("episodes.0.start_yaw", True), "episodes[0].start_yaw"),
    ("unknown_target", _set("episodes.0.target", "sofaa"), "episodes[0].target"),
    ("unknown_scene", _set("episodes.0.scene", "val_999"), "episodes[0].scene"),
    ("target_without_goals", _drop_sofa_goals, "episodes[0].target"),
    ("wrong_goal_ids", _set("episodes.0.goal_ids", [4]), "episodes[0].goal_ids"),
    ("float_goal_id", _set("episodes.0.goal_ids", [18.0]), "episodes[0].goal_ids[0]"),
    ("duplicate_episode_id", _duplicate_first_episode_id, "episodes[1].episode_id"),
    ("unknown_goal_category", _rename("goals.val_000.bed", "bedd"), "goals.val_000.bedd"),
    ("empty_goal_list", _set("goals.val_000.bed", []), "goals.val_000.bed"),
    (
        "goal_without_view_points",
        _set("goals.val_000.bed.0.view_points", []),
        "goals.val_000.bed[0].view_points",
    ),
    (
        "zero_instance_id",
        _set("goals.val_000.bed.0.instance_id", 0),
        "goals.val_000.bed[0].instance_id",
    ),
    (
        "nan_view_point",
        _set("goals.val_000.bed.0.view_points.0.1", math.nan),
        "goals.val_000.bed[0].view_points[0][1]",
    ),
    ("goals_not_object", _set("goals", []), "goals"),
    (
        "duplicate_key",
        _text(lambda text: text.replace('"split": "val"', '"split": "val", "split": "test"', 1)),
        "split",
    ),
]


@pytest.mark.parametrize(
    ("mutation", "field"), [c[1:] for c in BROKEN_FILES], ids=[c[0] for c in BROKEN_FILES]
)
def test_broken_episode_file(document, tmp_path, mutation, field):
    doc = copy.deepcopy(document)
    if getattr(mutation, "on_text", False):
        text = mutation(json.dumps(doc, indent=1))
    else:
        mutation(doc)
        text = json.dumps(doc, indent=1)
    path = _write(tmp_path, text)
    with pytest.raises(SceneError) as info:
        load_episodes(path)
    assert info.value.path == str(path)
    assert info.value.field == field, str(info.value)
    assert str(info.value).startswith(f"{path}: {field}: ")


def test_missing_and_unreadable_files_name_the_file(tmp_path):
    with pytest.raises(
        SceneError,
        match="not found; regenerate with `python -m objnav_env.pipelines.build_dataset`",
    ):
        load_episodes(tmp_path / "episodes.json")
    (tmp_path / "episodes.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(SceneError, match="episodes.json"):
        load_episodes(tmp_path / "episodes.json")


def test_the_shipped_files_load_unchanged(document, tmp_path):
    episodes = load_episodes(_write(tmp_path, document))
    assert len(episodes.episodes) == 5 and episodes.scenes == SCENES


# ------------------------------------------------------------------ checked against the scene
def _start_in_the_bed(doc: Doc) -> None:
    doc["episodes"][0]["start_position"] = [1.888, 4.634]  # the centre of bed 4


def _renumber_sofa_goal(instance_id: int) -> Callable[[Doc], None]:
    def mutate(doc: Doc) -> None:
        doc["goals"]["val_000"]["sofa"][0]["instance_id"] = instance_id
        for episode in doc["episodes"]:
            if episode["scene"] == "val_000" and episode["target"] == "sofa":
                episode["goal_ids"] = [instance_id]

    return mutate


def _corrupt_scene_file(root: Path) -> None:
    path = root / "val" / "val_000.json"
    path.write_text(path.read_text().replace('"name": "val_000"', '"name": ""', 1))


def _remove_scene_file(root: Path) -> None:
    (root / "val" / "val_000.json").unlink()


# (case id, mutation of the episode dict, mutation of the dataset folder, file named, field)
BROKEN_AGAINST_SCENE: list[
    tuple[str, Callable[[Doc], None] | None, Callable[[Path], None] | None, str, str]
] = [
    (
        "start_inside_furniture",
        _start_in_the_bed,
        None,
        "episodes.json",
        "episodes[0].start_position",
    ),
    (
        "start_outside_apartment",
        _set("episodes.0.start_position", [-40.0, 3.0]),
        None,
        "episodes.json",
        "episodes[0].start_position",
    ),
    (
        "goal_of_another_category",
        _renumber_sofa_goal(4),
        None,
        "episodes.json",
        "goals.val_000.sofa[0].instance_id",
    ),
    (
        "goal_not_in_scene",
        _renumber_sofa_goal(99),
        None,
        "episodes.json",
        "goals.val_000.sofa[0].instance_id",
    ),
    (
        "unreachable_target",
        _set("goals.val_000.sofa.0.view_points", [[-40.0, 3.0]]),
        None,
        "episodes.json",
        "episodes[0].target",
    ),
    (
        "wrong_geodesic_distance",
        _set("episodes.0.geodesic_distance", 0.5),
        None,
        "episodes.json",
        "episodes[0].geodesic_distance",
    ),
    ("corrupt_scene_file", None, _corrupt_scene_file, "val_000.json", "name"),
    ("missing_scene_file", None, _remove_scene_file, "val_000.json", None),
]


@pytest.mark.parametrize(
    ("mutation", "folder_mutation", "file", "field"),
    [c[1:] for c in BROKEN_AGAINST_SCENE],
    ids=[c[0] for c in BROKEN_AGAINST_SCENE],
)
def test_env_refuses_a_bad_episode_and_stays_usable(
    document, tmp_path, mutation, folder_mutation, file, field
):
    doc = copy.deepcopy(document)
    if mutation is not None:
        mutation(doc)
    _write(tmp_path, doc)
    if folder_mutation is not None:
        folder_mutation(tmp_path)
    env = gym.make(
        "objnav_env:ObjNav-v0", split="val", width=32, height=24, dataset_dir=str(tmp_path)
    )
    good = len(doc["episodes"]) - 1  # the val_001 episode
    first, _ = env.reset(seed=1, options={"episode_index": good})
    with pytest.raises(SceneError) as info:
        env.reset(seed=2, options={"episode_index": 0})
    assert info.value.path.endswith(file) and info.value.field == field, str(info.value)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))
    again, _ = env.reset(seed=1, options={"episode_index": good})  # nothing was half-loaded
    for key in first:
        np.testing.assert_array_equal(first[key], again[key], err_msg=key)
    env.close()


def test_verify_command_checks_a_whole_dataset(document, tmp_path, capsys):
    _write(tmp_path, document)
    assert check_split("val", tmp_path) == 5
    assert main(["--dataset-dir", str(tmp_path), "--split", "val"]) == 0
    doc = copy.deepcopy(document)
    _start_in_the_bed(doc)
    _write(tmp_path, doc)  # a rewritten file is read again
    assert main(["--dataset-dir", str(tmp_path), "--split", "val"]) == 1
    assert "episodes[0].start_position" in capsys.readouterr().out


def test_broken_cases_are_many():
    assert len(BROKEN_FILES) + len(BROKEN_AGAINST_SCENE) >= 35
    assert len({c[0] for c in BROKEN_FILES + BROKEN_AGAINST_SCENE}) == len(BROKEN_FILES) + len(
        BROKEN_AGAINST_SCENE
    )
