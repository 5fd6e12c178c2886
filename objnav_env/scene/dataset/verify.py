"""Checks of episodes against their scenes, and a command that checks a whole dataset.

:func:`~objnav_env.scene.dataset.episodes.load_episodes` checks what an episode file can
check alone; what needs the scene is here: the goal objects exist with the target's
category and have a footprint, the start is free space on the navigation grid, a
goal view point is reachable from it, and the stored geodesic distance (the SPL
denominator) is that path's length. The env runs :func:`check_episode` before it
loads an episode, so a bad episode is refused before anything changes.

The command ``python -m objnav_env.pipelines.verify_dataset`` checks a whole dataset.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich.progress import track

from objnav_env.scene.dataset.episodes import Episode, EpisodeSet
from objnav_env.scene.dataset.fields import goal_distance_field
from objnav_env.scene.dataset.library import (
    SceneAssets,
    SceneLibrary,
    load_split,
    split_dir,
)
from objnav_env.scene.spec import SceneError

#: Largest accepted difference between a stored and a recomputed geodesic distance, metres
#: (the grid's discretisation; shipped episodes are within 0.06 m).
GEODESIC_TOLERANCE = 0.1


def check_episode(
    episode: Episode,
    index: int,
    episodes: EpisodeSet,
    assets: SceneAssets,
    distance_field: np.ndarray,
    path: str | Path | None = None,
    check_geodesic: bool = True,
) -> None:
    """Check one episode against its scene.

    Args:
        episode: the episode.
        index: its position in the episode file (for the field path).
        episodes: the set it belongs to (for its goals).
        assets: its scene's assets.
        distance_field: (H, W) geodesic distance to the episode's goal view points, metres.
        path: the episode file, named in errors.
        check_geodesic: compare the stored geodesic distance with ``distance_field``'s; only
            meaningful on the navigation grid the episodes were made on (the default one).

    Raises:
        SceneError: naming ``path`` and the field (JSON path) at fault.
    """
    at = f"episodes[{index}]"
    objects = {obj.instance_id: obj for obj in assets.scene.objects}
    source = assets.scene.source or assets.scene.name
    for k, goal in enumerate(episodes.goals_of(episode)):
        where = f"goals.{episode.scene}.{episode.target}[{k}].instance_id"
        obj = objects.get(goal.instance_id)
        if obj is None:
            raise SceneError(
                f"no object with instance id {goal.instance_id} in {source}", path=path, field=where
            )
        if obj.category != episode.target:
            raise SceneError(
                f"object {goal.instance_id} in {source} is a {obj.category}, not a {episode.target}",
                path=path,
                field=where,
            )
        if not len(assets.footprints.get(goal.instance_id, ())):
            raise SceneError(
                f"object {goal.instance_id} has no footprint on the floor of {source}",
                path=path,
                field=where,
            )
    grid = assets.grid
    cell = grid.world_to_cell(np.asarray(episode.start_position))
    start = f"({episode.start_position[0]:g}, {episode.start_position[1]:g})"
    if not grid.in_bounds(cell):
        raise SceneError(
            f"start {start} is outside the apartment", path=path, field=f"{at}.start_position"
        )
    if not grid.free[cell[0], cell[1]]:
        raise SceneError(
            f"start {start} is not free space (inside or too close to furniture or a wall)",
            path=path,
            field=f"{at}.start_position",
        )
    distance = float(distance_field[cell[0], cell[1]])
    if not np.isfinite(distance):
        raise SceneError(
            f"no view point of a {episode.target} is reachable from the start {start}",
            path=path,
            field=f"{at}.target",
        )
    if check_geodesic and abs(distance - episode.geodesic_distance) > GEODESIC_TOLERANCE:
        raise SceneError(
            f"stored {episode.geodesic_distance:g} m but the shortest path from the start is {distance:.3f} m "
            "(SPL divides by it; regenerate the episodes)",
            path=path,
            field=f"{at}.geodesic_distance",
        )


def check_split(split: str, root: Path | None = None, progress: bool = False) -> int:
    """Check every scene file and episode of a split; return the number of episodes checked.

    Raises:
        SceneError: the first problem found.
    """
    episodes = load_split(split, str(root) if root else None)
    library = SceneLibrary(root, capacity=1)
    path = split_dir(split, root) / "episodes.json"
    fields: dict[tuple[str, str], np.ndarray] = {}
    ordered = sorted(range(len(episodes.episodes)), key=lambda i: episodes.episodes[i].scene)
    for index in track(ordered, description=f"checking {split}", disable=not progress):
        episode = episodes.episodes[index]
        assets = library.get(split, episode.scene)
        key = (episode.scene, episode.target)
        if key not in fields:
            fields = {k: v for k, v in fields.items() if k[0] == episode.scene}
            fields[key] = goal_distance_field(assets.grid, episodes.goals_of(episode))
        check_episode(episode, index, episodes, assets, fields[key], path)
    return len(ordered)
