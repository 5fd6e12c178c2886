"""Locating the shipped dataset and caching per-scene derived data."""

from __future__ import annotations

import os
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.dataset.episodes import EpisodeSet, load_episodes
from objnav_env.scene.io.scenes import load_scene
from objnav_env.scene.meshes import Part, scene_parts
from objnav_env.scene.navigation.goals import (
    footprint_cells,
    parts_by_instance,
    sample_points,
)
from objnav_env.scene.navigation.navgrid import NavGrid, NavGridConfig, build_navgrid
from objnav_env.scene.spec import Scene, SceneError

SPLITS = ("train", "val", "test")
#: Environment variable that points the env at another dataset folder.
DATASET_ENV_VAR = "OBJNAV_SCENES"


def dataset_dir() -> Path:
    """The dataset folder: ``$OBJNAV_SCENES`` if set, else the shipped ``scenes/``.

    The shipped folder is the installed package ``objnav_env.scenes`` (the repository's
    ``scenes/`` directory), found the same way in editable and regular installs.
    """
    override = os.environ.get(DATASET_ENV_VAR)
    if override:
        return Path(override)
    return Path(str(resources.files("objnav_env.scenes")))


def split_dir(split: str, root: Path | None = None) -> Path:
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; known: {', '.join(SPLITS)}")
    return (root or dataset_dir()) / split


def load_split(split: str, root: str | None = None) -> EpisodeSet:
    """The episodes of one split (cached until the file changes)."""
    path = split_dir(split, Path(root) if root else None) / "episodes.json"
    if not path.is_file():
        return load_episodes(path)  # raises, naming the file
    info = path.stat()
    return _load_episodes_version(path, (info.st_mtime_ns, info.st_size))


@lru_cache(maxsize=6)
def _load_episodes_version(path: Path, stamp: tuple[int, int]) -> EpisodeSet:
    del stamp  # part of the cache key only
    return load_episodes(path)


@dataclass(frozen=True)
class SceneAssets:
    """A scene with everything derived from its geometry.

    Attributes:
        scene: the spec.
        parts: world-frame meshes.
        grid: navigation grid.
        footprints: target instance id → (K, 2) footprint cells on ``grid``.
        visibility_targets: target instance id → (P, 3) line-of-sight sample points, metres.
    """

    scene: Scene
    parts: tuple[Part, ...]
    grid: NavGrid
    footprints: dict[int, np.ndarray]
    visibility_targets: dict[int, np.ndarray]


def build_assets(scene: Scene, nav_config: NavGridConfig = NavGridConfig()) -> SceneAssets:
    """Derive meshes, the navigation grid and goal geometry of a scene."""
    parts = tuple(scene_parts(scene))
    grid = build_navgrid(parts, nav_config)
    by_instance = parts_by_instance(parts)
    targets = {o.instance_id for o in scene.objects if o.category in TARGET_CATEGORIES}
    footprints = {i: footprint_cells(by_instance[i], grid) for i in targets if i in by_instance}
    samples = {i: sample_points(by_instance[i]) for i in targets if i in by_instance}
    return SceneAssets(scene, parts, grid, footprints, samples)


class SceneLibrary:
    """Loads scenes of a dataset folder on demand and keeps the last few in memory.

    Args:
        root: dataset folder (default: :func:`dataset_dir`).
        nav_config: navigation grid settings.
        capacity: how many scenes to keep.
    """

    def __init__(
        self,
        root: Path | None = None,
        nav_config: NavGridConfig = NavGridConfig(),
        capacity: int = 4,
    ):
        self.root = root or dataset_dir()
        self.nav_config = nav_config
        self.capacity = capacity
        self._cache: OrderedDict[tuple[str, str], SceneAssets] = OrderedDict()

    def get(self, split: str, name: str) -> SceneAssets:
        key = (split, name)
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        path = split_dir(split, self.root) / f"{name}.json"
        if not path.exists():
            raise SceneError(
                "scene file not found; regenerate with `python -m objnav_env.pipelines.build_dataset`",
                path=path,
            )
        assets = build_assets(load_scene(path), self.nav_config)
        self._cache[key] = assets
        while len(self._cache) > self.capacity:
            self._cache.popitem(last=False)
        return assets
