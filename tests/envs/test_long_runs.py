"""Long runs stay flat: resets across scenes keep memory bounded, closed envs leave nothing behind.

The default run does a short version of each check; ``pytest -m slow tests/envs/test_long_runs.py``
runs the long ones (thousands of resets, hundreds of envs).
"""

from __future__ import annotations

import gc
from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet
import pytest

import objnav_env  # noqa: F401

SMALL = {"split": "val", "width": 32, "height": 24}


def _resident_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    pytest.skip("no /proc/self/status on this system")


def _growth_over_resets(resets: int, scene_switch_every: int) -> float:
    """RSS growth, MB, over ``resets`` resets that change scene every ``scene_switch_every``
    resets, cycling through every val scene (after a warm-up pass that fills the bounded caches)."""
    env = gym.make("objnav_env:ObjNav-v0", **SMALL)
    by_scene = env.unwrapped.episodes.indices_by_scene
    scenes = sorted(by_scene)
    for scene in scenes * 2:  # warm-up: every scene twice (library and field caches fill)
        env.reset(seed=0, options={"episode_index": by_scene[scene][0]})
    gc.collect()
    before = _resident_mb()
    for k in range(resets):
        in_scene = by_scene[scenes[(k // scene_switch_every) % len(scenes)]]
        env.reset(seed=k, options={"episode_index": in_scene[k % len(in_scene)]})
        env.step(np.zeros(2, dtype=np.float32))
    gc.collect()
    growth = _resident_mb() - before
    env.close()
    return growth


def test_scene_switches_keep_memory_flat():
    # 20 scene loads (each of the 15 val scenes at least once): before the pybullet reference
    # workaround this grew by ~10 MB a load, ~200 MB here; the slow test below does 1000 loads.
    assert _growth_over_resets(20, scene_switch_every=1) < 50.0


def test_resets_within_one_scene_keep_memory_flat():
    assert _growth_over_resets(300, scene_switch_every=300) < 50.0


@pytest.mark.slow
def test_thousands_of_resets_across_scenes_keep_memory_flat():
    assert _growth_over_resets(3000, scene_switch_every=3) < 50.0


def _create_and_close(count: int) -> tuple[set[int], float]:
    ids = set()
    before = 0.0
    for k in range(count):
        env = gym.make("objnav_env:ObjNav-v0", **SMALL)
        env.reset(seed=k)
        env.step(np.zeros(2, dtype=np.float32))
        ids.add(env.unwrapped.sim.client._client)
        env.close()
        env.close()  # idempotent
        if k == 4:  # after the caches have filled
            gc.collect()
            before = _resident_mb()
    gc.collect()
    return ids, _resident_mb() - before


def _assert_no_residue(count: int) -> None:
    ids, growth = _create_and_close(count)
    for client in ids:  # pybullet reuses a freed id: one id here means none leaked
        assert not pybullet.getConnectionInfo(physicsClientId=client)["isConnected"]
    assert len(ids) == 1, ids
    assert growth < 50.0


def test_creating_and_closing_envs_leaves_no_residue():
    _assert_no_residue(30)


@pytest.mark.slow
def test_creating_and_closing_hundreds_of_envs_leaves_no_residue():
    _assert_no_residue(300)
