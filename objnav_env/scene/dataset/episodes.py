"""ObjectNav episodes and their goals, and the episode file format.

An episode file (``scenes/<split>/episodes.json``) holds, per scene, the goal
instances of every target category with their view points, and the episodes.
Positions are world-frame metres, yaws radians.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.io import validate as V
from objnav_env.scene.io.scenes import decode_json, read_text
from objnav_env.scene.spec import SceneError

EPISODES_FORMAT = "objnav_env.episodes"
EPISODES_VERSION = 1


@dataclass(frozen=True)
class Goal:
    """One goal instance.

    Attributes:
        instance_id: the object instance.
        category: its target category.
        position: (x, y, z) centre of its bounding box, metres.
        view_points: ((x, y), ...) navigable positions it is visible from within the
            success distance, metres.
    """

    instance_id: int
    category: str
    position: tuple[float, float, float]
    view_points: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Episode:
    """One ObjectNav episode.

    Attributes:
        episode_id: unique within its split.
        scene: scene name (file stem in the split folder).
        start_position: (x, y) of the robot's start, metres.
        start_yaw: start heading, radians.
        target: target category name.
        goal_ids: instance ids of all instances of the target category with view points.
        geodesic_distance: shortest path length from the start to the nearest view point, metres.
        euclidean_distance: straight-line distance from the start to the nearest view point, metres.
    """

    episode_id: str
    scene: str
    start_position: tuple[float, float]
    start_yaw: float
    target: str
    goal_ids: tuple[int, ...]
    geodesic_distance: float
    euclidean_distance: float


@dataclass(frozen=True)
class EpisodeSet:
    """The episodes of one split and the goals of its scenes.

    Attributes:
        split: "train", "val" or "test".
        goals: scene name → target category → goals.
        episodes: the episodes, in a fixed order.
    """

    split: str
    goals: dict[str, dict[str, tuple[Goal, ...]]]
    episodes: tuple[Episode, ...]

    def goals_of(self, episode: Episode) -> tuple[Goal, ...]:
        """The goal instances of an episode."""
        return self.goals[episode.scene][episode.target]

    @property
    def scenes(self) -> tuple[str, ...]:
        return tuple(sorted(self.goals))

    @cached_property
    def indices_by_scene(self) -> Mapping[str, tuple[int, ...]]:
        """Scene name → the indices (into ``episodes``) of its episodes, in episode order."""
        by_scene: dict[str, list[int]] = {}
        for index, episode in enumerate(self.episodes):
            by_scene.setdefault(episode.scene, []).append(index)
        return {scene: tuple(indices) for scene, indices in by_scene.items()}


def _round(values, digits: int = 3) -> list[float]:
    return [round(float(v), digits) for v in values]


def episodes_to_dict(episode_set: EpisodeSet) -> dict:
    return {
        "format": EPISODES_FORMAT,
        "version": EPISODES_VERSION,
        "split": episode_set.split,
        "goals": {
            scene: {
                category: [
                    {
                        "instance_id": g.instance_id,
                        "position": _round(g.position),
                        "view_points": [_round(p, 2) for p in g.view_points],
                    }
                    for g in goals
                ]
                for category, goals in by_category.items()
            }
            for scene, by_category in episode_set.goals.items()
        },
        "episodes": [
            {
                "episode_id": e.episode_id,
                "scene": e.scene,
                "start_position": _round(e.start_position),
                "start_yaw": round(e.start_yaw, 4),
                "target": e.target,
                "goal_ids": list(e.goal_ids),
                "geodesic_distance": round(e.geodesic_distance, 3),
                "euclidean_distance": round(e.euclidean_distance, 3),
            }
            for e in episode_set.episodes
        ],
    }


def save_episodes(episode_set: EpisodeSet, path: str | Path) -> None:
    """Write an episode file (compact JSON)."""
    Path(path).write_text(json.dumps(episodes_to_dict(episode_set), separators=(",", ":")))


def load_episodes(path: str | Path) -> EpisodeSet:
    """Read and validate an episode file.

    Checks the schema (every field present, known and of the right type, numbers
    finite) and the file's own consistency: each episode's scene and target have
    goals, its goal ids are exactly those goals, and episode ids are unique. What
    needs the scene itself (goal objects exist, the start is free, a goal is
    reachable) is :func:`objnav_env.scene.dataset.verify.check_episode`, run by the env
    before it loads an episode.

    Raises:
        SceneError: naming the file and the field (JSON path) of the first problem.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneError(
            "episode file not found; regenerate with `python -m objnav_env.pipelines.build_dataset` "
            "or import scenes with its --import option",
            path=path,
            field=V.ROOT,
        )
    data = decode_json(read_text(path), path)
    try:
        V.check_header(data, EPISODES_FORMAT, (EPISODES_VERSION,))
        return EPISODES_DOCUMENT(data, V.ROOT)
    except V.FieldError as error:
        raise SceneError(error.message, path=path, field=error.field) from None


# --------------------------------------------------------------------------- schema
_XY = V.vector(2, V.number(), "numbers (x, y)")
_GOAL = V.record(
    (
        V.Field("instance_id", V.integer(low=1)),
        V.Field("position", V.vector(3, V.number(), "numbers (x, y, z)")),
        V.Field("view_points", V.array(_XY)),
    )
)


def _goals_of_category(entries: object, where: str) -> list[dict]:
    goals = V.array(_GOAL)(entries, where)
    if not goals:
        raise V.FieldError("a category listed under goals needs at least one goal", where)
    for index, goal in enumerate(goals):
        if not goal["view_points"]:
            raise V.FieldError(
                "a goal needs at least one view point", V.join(V.join(where, index), "view_points")
            )
    return list(goals)


_GOALS = V.mapping(
    V.string(), V.mapping(V.choice(TARGET_CATEGORIES, "target category"), _goals_of_category)
)
_EPISODE = V.record(
    (
        V.Field("episode_id", V.string()),
        V.Field("scene", V.string()),
        V.Field("start_position", _XY),
        V.Field("start_yaw", V.number()),
        V.Field("target", V.choice(TARGET_CATEGORIES, "target category")),
        V.Field("goal_ids", V.array(V.integer(low=1))),
        V.Field("geodesic_distance", V.number(low=0.0)),
        V.Field("euclidean_distance", V.number(low=0.0)),
    ),
    Episode,
)


def _check_document(values: dict, where: str) -> None:
    """Cross-field rules: episodes refer to listed goals, ids unique, something to run."""
    del where
    goals = values["goals"]
    seen: set[str] = set()
    if not values["episodes"]:
        raise V.FieldError("the file holds no episodes", "episodes")
    for index, episode in enumerate(values["episodes"]):
        at = f"episodes[{index}]"
        if episode.episode_id in seen:
            raise V.FieldError(f"duplicate episode id {episode.episode_id!r}", f"{at}.episode_id")
        seen.add(episode.episode_id)
        if episode.scene not in goals:
            raise V.FieldError(f"scene {episode.scene!r} has no entry under goals", f"{at}.scene")
        if episode.target not in goals[episode.scene]:
            raise V.FieldError(
                f"scene {episode.scene!r} has no {episode.target} goals (it lists: "
                f"{', '.join(goals[episode.scene]) or 'none'})",
                f"{at}.target",
            )
        listed = sorted(g["instance_id"] for g in goals[episode.scene][episode.target])
        if sorted(episode.goal_ids) != listed:
            raise V.FieldError(
                f"expected the ids of the scene's {episode.target} goals, {listed}",
                f"{at}.goal_ids",
            )


def _episode_set(
    format: str, version: int, split: str, goals: dict, episodes: tuple[Episode, ...]
) -> EpisodeSet:
    """The checked document as an :class:`EpisodeSet` (goals become :class:`Goal` tuples)."""
    del format, version  # checked by the header fields
    by_scene = {
        scene: {
            category: tuple(
                Goal(g["instance_id"], category, g["position"], g["view_points"]) for g in entries
            )
            for category, entries in by_category.items()
        }
        for scene, by_category in goals.items()
    }
    return EpisodeSet(split, by_scene, episodes)


EPISODES_DOCUMENT = V.record(
    (
        *V.header(EPISODES_FORMAT, (EPISODES_VERSION,)),
        V.Field("split", V.string()),
        V.Field("goals", _GOALS),
        V.Field("episodes", V.array(_EPISODE)),
    ),
    _episode_set,
    _check_document,
)
