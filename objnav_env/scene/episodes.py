"""ObjectNav episodes and their goals, and the episode file format.

An episode file (``scenes/<split>/episodes.json``) holds, per scene, the goal
instances of every target category with their view points, and the episodes.
Positions are world-frame metres, yaws radians.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from objnav_env.categories import TARGET_CATEGORIES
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

    Raises:
        SceneError: naming the file and field of anything malformed.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(), parse_constant=_reject_constant)
    except FileNotFoundError:
        raise SceneError("episode file not found; regenerate with `python -m objnav_env.scene.dataset`", path=path) from None
    except (json.JSONDecodeError, ValueError) as error:
        raise SceneError(f"not valid JSON ({error})", path=path) from None
    try:
        return _parse(data, path)
    except (KeyError, TypeError, IndexError) as error:
        raise SceneError(f"malformed episode file ({type(error).__name__}: {error})", path=path) from None


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed")


def _parse(data: dict, path: Path) -> EpisodeSet:
    if not isinstance(data, dict) or data.get("format") != EPISODES_FORMAT:
        raise SceneError(f"expected an object with format {EPISODES_FORMAT!r}", path=path, field="format")
    if data.get("version") != EPISODES_VERSION:
        raise SceneError(f"unsupported version {data.get('version')!r}; supported: {EPISODES_VERSION}", path=path, field="version")
    goals: dict[str, dict[str, tuple[Goal, ...]]] = {}
    for scene, by_category in data["goals"].items():
        goals[scene] = {}
        for category, entries in by_category.items():
            if category not in TARGET_CATEGORIES:
                raise SceneError(f"unknown target category {category!r}", path=path, field=f"goals.{scene}.{category}")
            goals[scene][category] = tuple(
                Goal(
                    int(g["instance_id"]),
                    category,
                    tuple(float(v) for v in g["position"]),  # type: ignore[arg-type]
                    tuple((float(p[0]), float(p[1])) for p in g["view_points"]),
                )
                for g in entries
            )
    episodes = []
    for index, e in enumerate(data["episodes"]):
        field = f"episodes[{index}]"
        if e["scene"] not in goals or e["target"] not in goals[e["scene"]]:
            raise SceneError(f"no goals for scene {e['scene']!r} and target {e['target']!r}", path=path, field=field)
        episodes.append(
            Episode(
                str(e["episode_id"]),
                str(e["scene"]),
                (float(e["start_position"][0]), float(e["start_position"][1])),
                float(e["start_yaw"]),
                str(e["target"]),
                tuple(int(i) for i in e["goal_ids"]),
                float(e["geodesic_distance"]),
                float(e["euclidean_distance"]),
            )
        )
    return EpisodeSet(str(data["split"]), goals, tuple(episodes))
