"""Import of a Habitat ObjectNav-v1 dataset (split file or content files) as an episode set,
with every field checked and named in its error."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.dataset.episodes import Episode, EpisodeSet, Goal

#: First component of the ``scene_id`` of exported episodes.
from objnav_env.scene.dataset.habitat.frames import (
    CONTENT_DIR,
    HABITAT_SUFFIX,
    SCENE_ID_SEPARATOR,
    from_habitat_position,
    quaternion_to_yaw,
    scene_basename,
    scene_name,
)
from objnav_env.scene.io import validate as V
from objnav_env.scene.io.scenes import decode_json, read_text
from objnav_env.scene.spec import SceneError


def import_habitat(path: str | Path, split: str | None = None) -> EpisodeSet:
    """Read a Habitat ObjectNav-v1 dataset into an episode set.

    Reads the split file; if its ``episodes`` list is empty, reads every
    ``content/*.json.gz`` next to it (in name order), as Habitat does. Files may be
    gzip-compressed or plain JSON. Positions are converted to our frame (metres); the
    height of agent positions (Habitat y, the floor) is dropped, as our floor is z = 0.
    Yaws (radians in [-π, π)) come from the start rotations; an episode's goal ids are
    all goals of its category in its scene; an integer ``episode_id`` becomes a string.
    Episode ids need only be unique within a scene (habitat-lab renumbers them per scene):
    if one occurs in more than one scene, every id becomes ``<scene>:<id>``, else the ids
    are kept.
    View point rotations, ``iou`` and other fields we do not model are not kept (a view
    point's rotation need only be 4 finite numbers).

    Args:
        path: the split file, e.g. ``.../val/val.json.gz``.
        split: split name of the result (default: the file name without ``.json.gz``).

    Returns:
        The episodes in file order and the goals by scene name (scene_id basename
        without extensions, see :func:`scene_name`) and category.

    Raises:
        SceneError: naming the file and the field (e.g. ``episodes[3].start_rotation``)
            of the first problem: a missing key, a wrong type, a non-finite number, an
            unknown category, an episode whose category has no goals in its scene, a
            rotation that is not a unit yaw-only quaternion, an episode id repeated within
            a scene, or no episodes at all.
    """
    path = Path(path)
    document = _read_document(path)
    name = split if split is not None else _split_name(path)
    try:
        if not name.strip() or "/" in name or "\\" in name:
            raise V.FieldError(
                f"split name {name!r} must be non-empty and hold no path separator", V.ROOT
            )
        inline = _check_top_level(document, V.ROOT)
    except V.FieldError as error:
        raise SceneError(error.message, path=path, field=error.field) from None
    if inline:
        sources = [(path, document)]
    else:
        files = sorted((path.parent / CONTENT_DIR).glob(f"*{HABITAT_SUFFIX}"))
        if not files:
            raise SceneError(
                f"the split file lists no episodes and there is no {CONTENT_DIR}/*{HABITAT_SUFFIX} next to it",
                path=path,
                field="episodes",
            )
        sources = [(file, _read_document(file)) for file in files]
    state = _ImportState()
    for source, data in sources:
        try:
            state.add(data)
        except V.FieldError as error:
            raise SceneError(error.message, path=source, field=error.field) from None
    if not state.episodes:
        raise SceneError("the dataset holds no episodes", path=path, field="episodes")
    return EpisodeSet(name, state.goals, _unique_ids(state.episodes, path))


def _unique_ids(episodes: list[Episode], path: Path) -> tuple[Episode, ...]:
    """The episodes, their ids made ``<scene>:<id>`` if any id occurs in two scenes."""
    scenes_of: dict[str, set[str]] = {}
    for episode in episodes:
        scenes_of.setdefault(episode.episode_id, set()).add(episode.scene)
    if all(len(scenes) == 1 for scenes in scenes_of.values()):
        return tuple(episodes)
    renamed = tuple(
        replace(e, episode_id=f"{e.scene}{SCENE_ID_SEPARATOR}{e.episode_id}") for e in episodes
    )
    seen: set[str] = set()
    for index, episode in enumerate(renamed):
        if episode.episode_id in seen:  # only if scene names or ids hold the separator
            raise SceneError(
                "episode ids clash across scenes and the scene-qualified id "
                f"{episode.episode_id!r} is not unique either",
                path=path,
                field=V.join(V.join("episodes", index), "episode_id"),
            )
        seen.add(episode.episode_id)
    return renamed


class _ImportState:
    """Goals and episodes gathered over the files of one dataset."""

    def __init__(self) -> None:
        self.by_key: dict[str, tuple[str, tuple[Goal, ...]]] = {}  # goals key -> (category, goals)
        self.goals: dict[str, dict[str, tuple[Goal, ...]]] = {}  # scene -> category -> goals
        self.basenames: dict[str, str] = {}  # scene name -> scene_id basename
        self.episodes: list[Episode] = []
        self.ids: set[tuple[str, str]] = set()  # (scene, episode id): unique within a scene

    def add(self, document: Any) -> None:
        has_episodes = _check_top_level(document, V.ROOT)
        if "goals_by_category" in document:
            self._add_goals(document["goals_by_category"], "goals_by_category")
        elif has_episodes:
            raise V.FieldError("missing required field 'goals_by_category'", "goals_by_category")
        for index, value in enumerate(document["episodes"]):
            self._add_episode(value, V.join("episodes", index))

    def _add_goals(self, value: Any, where: str) -> None:
        V.json_object(value, where)
        for key, entries in value.items():
            at = V.join(where, key)
            category = next((c for c in TARGET_CATEGORIES if key.endswith(f"_{c}")), None)
            if category is None or len(key) <= len(category) + 1:
                raise V.FieldError(
                    f"expected a key '<scene basename>_<category>' with a target category "
                    f"({', '.join(TARGET_CATEGORIES)}), got {key!r}",
                    at,
                )
            if key in self.by_key:
                raise V.FieldError("these goals appear in more than one file of the dataset", at)
            basename = key[: -len(category) - 1]
            scene = scene_name(basename)
            if self.basenames.setdefault(scene, basename) != basename:
                raise V.FieldError(
                    f"scene basenames {self.basenames[scene]!r} and {basename!r} both give scene name {scene!r}",
                    at,
                )
            goals = _parse_goals(entries, at, category)
            known = {g.instance_id for gs in self.goals.get(scene, {}).values() for g in gs}
            for index, goal in enumerate(goals):
                if goal.instance_id in known:
                    raise V.FieldError(
                        f"object_id {goal.instance_id} appears more than once in scene {scene!r}",
                        V.join(V.join(at, index), "object_id"),
                    )
                known.add(goal.instance_id)
            self.by_key[key] = (category, goals)
            self.goals.setdefault(scene, {})[category] = goals

    def _add_episode(self, value: Any, where: str) -> None:
        V.json_object(value, where)
        raw_id = _member(value, "episode_id", where)
        if isinstance(raw_id, int) and not isinstance(raw_id, bool):
            episode_id = str(raw_id)
        else:
            episode_id = V.string()(raw_id, V.join(where, "episode_id"))
        scene_id = V.string()(_member(value, "scene_id", where), V.join(where, "scene_id"))
        if (scene_name(scene_id), episode_id) in self.ids:
            raise V.FieldError(
                f"duplicate episode id {episode_id!r} in scene {scene_name(scene_id)!r}",
                V.join(where, "episode_id"),
            )
        hx, _, hz = _VECTOR3(
            _member(value, "start_position", where), V.join(where, "start_position")
        )
        yaw = _yaw(_member(value, "start_rotation", where), V.join(where, "start_rotation"))
        at_info = V.join(where, "info")
        info = V.json_object(_member(value, "info", where), at_info)
        geodesic = _DISTANCE(
            _member(info, "geodesic_distance", at_info), V.join(at_info, "geodesic_distance")
        )
        euclidean = _DISTANCE(
            _member(info, "euclidean_distance", at_info), V.join(at_info, "euclidean_distance")
        )
        at_category = V.join(where, "object_category")
        category = _TARGET(_member(value, "object_category", where), at_category)
        key = f"{scene_basename(scene_id)}_{category}"
        if key not in self.by_key:
            raise V.FieldError(
                f"no {category} goals for scene_id {scene_id!r}: goals_by_category has no key {key!r}",
                at_category,
            )
        goals = self.by_key[key][1]
        if "closest_goal_object_id" in info and info["closest_goal_object_id"] is not None:
            at_closest = V.join(at_info, "closest_goal_object_id")
            closest = V.integer()(info["closest_goal_object_id"], at_closest)
            if closest not in {g.instance_id for g in goals}:
                raise V.FieldError(
                    f"object {closest} is not one of the episode's {category} goals", at_closest
                )
        self.ids.add((scene_name(scene_id), episode_id))
        self.episodes.append(
            Episode(
                episode_id=episode_id,
                scene=scene_name(scene_id),
                start_position=(hx + 0.0, -hz + 0.0),
                start_yaw=yaw,
                target=category,
                goal_ids=tuple(g.instance_id for g in goals),
                geodesic_distance=geodesic,
                euclidean_distance=euclidean,
            )
        )


_VECTOR3 = V.vector(3, V.number(), "numbers [x, y, z]")
_QUATERNION = V.vector(4, V.number(), "numbers [x, y, z, w]")
_DISTANCE = V.number(low=0.0)
_TARGET = V.choice(TARGET_CATEGORIES, "target category")
_CATEGORY_MAP = V.mapping(V.string(), V.integer())


def _yaw(value: Any, where: str) -> float:
    try:
        return quaternion_to_yaw(_QUATERNION(value, where))
    except ValueError as error:
        raise V.FieldError(str(error), where) from None


def _nonempty_array(value: Any, where: str, items: str, when_empty: str) -> None:
    if not isinstance(value, list):
        raise V.FieldError(f"expected an array of {items}, got {V.describe(value)}", where)
    if not value:
        raise V.FieldError(when_empty, where)


def _parse_goals(entries: Any, where: str, category: str) -> tuple[Goal, ...]:
    _nonempty_array(entries, where, "goals", "a key of goals_by_category needs at least one goal")
    goals = []
    for index, entry in enumerate(entries):
        at = V.join(where, index)
        V.json_object(entry, at)
        position = from_habitat_position(
            _VECTOR3(_member(entry, "position", at), V.join(at, "position"))
        )
        object_id = V.integer(low=1)(_member(entry, "object_id", at), V.join(at, "object_id"))
        at_category = V.join(at, "object_category")
        found = _TARGET(_member(entry, "object_category", at), at_category)
        if found != category:
            raise V.FieldError(f"expected {category!r} as in the key, got {found!r}", at_category)
        at_views = V.join(at, "view_points")
        views = _member(entry, "view_points", at)
        _nonempty_array(views, at_views, "view points", "a goal needs at least one view point")
        points = []
        for number, view in enumerate(views):
            at_view = V.join(at_views, number)
            V.json_object(view, at_view)
            at_state = V.join(at_view, "agent_state")
            state = V.json_object(_member(view, "agent_state", at_view), at_state)
            vx, vy, _ = from_habitat_position(
                _VECTOR3(_member(state, "position", at_state), V.join(at_state, "position"))
            )
            if "rotation" in state:
                _QUATERNION(state["rotation"], V.join(at_state, "rotation"))
            if "iou" in view and view["iou"] is not None:
                V.number()(view["iou"], V.join(at_view, "iou"))
            points.append((vx, vy))
        goals.append(Goal(object_id, category, position, tuple(points)))
    return tuple(goals)


def _check_top_level(document: Any, where: str) -> bool:
    """Check the shape every split and content file shares; True if it lists episodes."""
    if not isinstance(document, dict):
        raise V.FieldError(
            f"expected a JSON object at the top level, got {V.describe(document)}", where
        )
    V.json_object(document, where)
    episodes = _member(document, "episodes", where)
    if not isinstance(episodes, list):
        raise V.FieldError(
            f"expected an array, got {V.describe(episodes)}", V.join(where, "episodes")
        )
    for name in ("category_to_task_category_id", "category_to_scene_annotation_category_id"):
        if name in document:
            _CATEGORY_MAP(document[name], V.join(where, name))
    return bool(episodes)


def _member(value: dict[str, Any], key: str, where: str) -> Any:
    if key not in value:
        raise V.FieldError(f"missing required field {key!r}", V.join(where, key))
    return value[key]


def _read_document(path: Path) -> Any:
    """Decode a (gzip-compressed or plain) JSON file strictly, within ``OBJNAV_MAX_JSON_MB``;
    errors name the file (:func:`~objnav_env.scene.io.scenes.read_text`)."""
    return decode_json(read_text(path), path)


def _split_name(path: Path) -> str:
    name = path.name
    for suffix in (HABITAT_SUFFIX, ".json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem
