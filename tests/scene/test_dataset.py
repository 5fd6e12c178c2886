"""The shipped dataset: sizes, validity, and that every val/test episode is solvable."""

import numpy as np
import pytest

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.dataset.fields import goal_distance_field
from objnav_env.scene.dataset.library import SceneLibrary, dataset_dir, load_split
from objnav_env.scene.io.scenes import load_scene

MINIMUM = {"train": (60, 1000), "val": (15, 300), "test": (15, 300)}


@pytest.mark.parametrize("split", sorted(MINIMUM))
def test_split_sizes_and_scene_files(split):
    episodes = load_split(split)
    scenes, count = MINIMUM[split]
    assert len(episodes.scenes) >= scenes
    assert len(episodes.episodes) >= count
    for name in episodes.scenes:
        path = dataset_dir() / split / f"{name}.json"
        scene = load_scene(path)
        assert scene.name == name
        assert 40.0 <= scene.area <= 150.0
        assert 3 <= len(scene.rooms) <= 8
    ids = [e.episode_id for e in episodes.episodes]
    assert len(set(ids)) == len(ids)
    assert {e.target for e in episodes.episodes} == set(TARGET_CATEGORIES)
    by_scene = episodes.indices_by_scene
    assert sorted(by_scene) == list(episodes.scenes)
    assert sorted(i for indices in by_scene.values() for i in indices) == list(range(len(ids)))
    for scene, indices in by_scene.items():
        assert list(indices) == sorted(indices)
        assert all(episodes.episodes[i].scene == scene for i in indices)


@pytest.mark.parametrize("split", ["val", "test"])
def test_every_episode_is_solvable(split):
    """Recompute each episode's geodesic distance from the scene files: finite and as stored."""
    episodes = load_split(split)
    library = SceneLibrary()
    fields = {}
    for episode in episodes.episodes:
        assets = library.get(split, episode.scene)
        key = (episode.scene, episode.target)
        if key not in fields:
            fields[key] = goal_distance_field(assets.grid, episodes.goals_of(episode))
        row, col = assets.grid.world_to_cell(np.asarray(episode.start_position))
        distance = fields[key][row, col]
        assert np.isfinite(distance), episode.episode_id
        assert distance == pytest.approx(episode.geodesic_distance, abs=0.06), episode.episode_id
        assert assets.grid.free[row, col], episode.episode_id
        goal_ids = {g.instance_id for g in episodes.goals_of(episode)}
        assert set(episode.goal_ids) == goal_ids
        assert all(
            episode.target == obj.category
            for obj in assets.scene.objects
            if obj.instance_id in goal_ids
        )
