"""Export of an episode set in Habitat's ObjectNav-v1 layout (split file, content files, scene
assets)."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.dataset.episodes import Episode, EpisodeSet, Goal
from objnav_env.scene.dataset.habitat.assets import export_scene_assets, write_scene_dataset_config

#: First component of the ``scene_id`` of exported episodes.
from objnav_env.scene.dataset.habitat.frames import (
    CONTENT_DIR,
    HABITAT_SUFFIX,
    POSITION_DIGITS,
    SCENE_ID_PREFIX,
    SCENES_DIR,
    VIEW_POINT_IOU,
    category_maps,
    habitat_scene_id,
    rounded,
    scene_basename,
    to_habitat_position,
    yaw_to_quaternion,
)
from objnav_env.scene.dataset.library import split_dir
from objnav_env.scene.io.scenes import load_scene
from objnav_env.scene.spec import Scene


def export_habitat(
    episodes: EpisodeSet,
    out: str | Path,
    *,
    dataset_dir: str | Path | None = None,
    scenes_dir: str | Path | None = None,
    meshes: bool = True,
) -> list[Path]:
    """Write an episode set as a Habitat ObjectNav-v1 dataset, with its scenes as meshes.

    Writes ``<out>/<split>/<split>.json.gz`` (no episodes inline, the category maps) and
    ``<out>/<split>/content/<scene>.json.gz`` for every scene with goals; with ``meshes``,
    also each of those scenes' assets (:func:`export_scene_assets`) under ``scenes_dir`` and
    the scene dataset config (see the module docstring for the layout). Episode files are
    gzip-compressed compact JSON with a zero timestamp, and the same input gives
    byte-identical files throughout. Existing files of the same names are replaced, and other
    ``*.json.gz`` files in ``content/`` are removed (Habitat would read them as episodes of
    this split). Every scene is loaded (and checked) before anything is written.

    Args:
        episodes: the episodes and goals (positions in our world frame, metres).
        out: dataset root folder.
        dataset_dir: the dataset folder whose ``<split>/<scene>.json`` scene files are
            exported (default: ``$OBJNAV_SCENES`` or the shipped ``scenes/``, as
            :func:`~objnav_env.scene.dataset.library.load_split`).
        scenes_dir: the scenes folder ``scene_id`` is relative to (Habitat's
            ``dataset.scenes_dir``); default ``<out>/scene_datasets``.
        meshes: write the scene assets; False writes only the episode files (whose
            ``scene_id`` still names where the meshes would be).

    Returns:
        The written paths: the split file first, then the content files by scene name;
        with ``meshes`` then each scene's assets (by scene name; per scene the render mesh,
        semantic mesh, semantic descriptor and stage config) and last the scene dataset
        config.

    Raises:
        ValueError: an episode's scene or target has no goals in ``episodes.goals``, or a
            goal's instance id is no object of its scene.
        SceneError: a scene file is missing or invalid.
    """
    split = episodes.split
    folder = Path(out) / split
    by_scene: dict[str, list[Episode]] = {}
    for episode in episodes.episodes:
        if not episodes.goals.get(episode.scene, {}).get(episode.target):
            raise ValueError(
                f"episode {episode.episode_id!r}: scene {episode.scene!r} has no {episode.target} goals"
            )
        by_scene.setdefault(episode.scene, []).append(episode)
    scenes = _load_scenes(episodes, dataset_dir) if meshes else {}
    (folder / CONTENT_DIR).mkdir(parents=True, exist_ok=True)
    maps = category_maps()
    split_path = folder / f"{split}{HABITAT_SUFFIX}"
    _write_gzip_json(split_path, {"episodes": [], **maps})
    written = [split_path]
    for scene in sorted(episodes.goals):
        scene_id = habitat_scene_id(split, scene)
        key = scene_basename(scene_id)
        goals = {
            f"{key}_{category}": [
                _goal_to_habitat(goal) for goal in episodes.goals[scene][category]
            ]
            for category in TARGET_CATEGORIES
            if category in episodes.goals[scene]
        }
        document = {
            "goals_by_category": goals,
            "episodes": [
                _episode_to_habitat(e, scene_id, episodes.goals[scene][e.target])
                for e in by_scene.get(scene, [])
            ],
            **maps,
        }
        path = folder / CONTENT_DIR / f"{scene}{HABITAT_SUFFIX}"
        _write_gzip_json(path, document)
        written.append(path)
    for stale in (folder / CONTENT_DIR).glob(f"*{HABITAT_SUFFIX}"):
        if stale not in written:
            stale.unlink()
    if meshes:
        root = Path(scenes_dir) if scenes_dir is not None else Path(out) / SCENES_DIR
        for name, scene in scenes.items():
            target = root / Path(habitat_scene_id(split, name)).parent
            written.extend(export_scene_assets(scene, target, name))
        written.append(write_scene_dataset_config(root / SCENE_ID_PREFIX))
    return written


def _load_scenes(episodes: EpisodeSet, dataset_dir: str | Path | None) -> dict[str, Scene]:
    """The scenes with goals, by name, each checked to hold its goals' instances."""
    root = Path(dataset_dir) if dataset_dir is not None else None
    scenes = {}
    for name in sorted(episodes.goals):
        scene = load_scene(split_dir(episodes.split, root) / f"{name}.json")
        ids = {obj.instance_id for obj in scene.objects}
        for category, goals in episodes.goals[name].items():
            missing = sorted(g.instance_id for g in goals if g.instance_id not in ids)
            if missing:
                raise ValueError(
                    f"scene {name!r} has no object(s) {missing} of its {category} goals"
                )
        scenes[name] = scene
    return scenes


def _goal_to_habitat(goal: Goal) -> dict[str, Any]:
    gx, gy, _ = goal.position
    return {
        "position": to_habitat_position(*goal.position),
        "radius": None,
        "object_id": goal.instance_id,
        "object_name": f"{goal.category}_{goal.instance_id}",
        "object_name_id": None,
        "object_category": goal.category,
        "room_id": None,
        "room_name": None,
        "view_points": [
            {
                "agent_state": {
                    "position": to_habitat_position(vx, vy),
                    "rotation": yaw_to_quaternion(math.atan2(gy - vy, gx - vx)),
                },
                "iou": VIEW_POINT_IOU,
            }
            for vx, vy in goal.view_points
        ],
    }


def _closest_goal(episode: Episode, goals: tuple[Goal, ...]) -> int:
    """Instance id of the goal whose nearest view point is nearest to the start (straight line)."""
    sx, sy = episode.start_position

    def distance(goal: Goal) -> float:
        return min((math.hypot(vx - sx, vy - sy) for vx, vy in goal.view_points), default=math.inf)

    return min(goals, key=distance).instance_id


def _episode_to_habitat(episode: Episode, scene_id: str, goals: tuple[Goal, ...]) -> dict[str, Any]:
    return {
        "episode_id": episode.episode_id,
        "scene_id": scene_id,
        "start_position": to_habitat_position(*episode.start_position),
        "start_rotation": yaw_to_quaternion(episode.start_yaw),
        "info": {
            "geodesic_distance": rounded(episode.geodesic_distance, POSITION_DIGITS),
            "euclidean_distance": rounded(episode.euclidean_distance, POSITION_DIGITS),
            "closest_goal_object_id": _closest_goal(episode, goals),
        },
        "goals": [],
        "start_room": None,
        "shortest_paths": None,
        "object_category": episode.target,
    }


def _write_gzip_json(path: Path, document: dict[str, Any]) -> None:
    text = json.dumps(document, separators=(",", ":"), allow_nan=False)
    path.write_bytes(gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0))
