"""Long runs stay flat: resets keep memory bounded, closed envs leave no connected client."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet
import pytest

import objnav_env  # noqa: F401


def _resident_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    pytest.skip("no /proc/self/status on this system")


def _resets_across_scenes(resets: int) -> float:
    """RSS growth, MB, over ``resets`` resets cycling through every val scene (after a warm-up
    pass that fills the bounded caches once)."""
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48)
    episodes = len(env.unwrapped.episodes.episodes)
    scenes = sorted({e.scene for e in env.unwrapped.episodes.episodes})
    first_of_scene = [next(i for i, e in enumerate(env.unwrapped.episodes.episodes) if e.scene == s) for s in scenes]
    for index in first_of_scene * 2:  # warm-up: every scene twice (library and field caches fill)
        env.reset(seed=index, options={"episode_index": index})
    before = _resident_mb()
    for k in range(resets):
        env.reset(seed=k, options={"episode_index": (k * 7) % episodes})
        env.step(np.zeros(2, dtype=np.float32))
    growth = _resident_mb() - before
    env.close()
    return growth


_LEAK = (
    "known: each scene load grows resident memory by ~10 MB (measured: 45 loads of the val scenes "
    "+446 MB); it survives resetSimulation and a fresh pybullet client in the same process, and is "
    "not the textures; open in issue 7"
)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=_LEAK)
def test_resets_across_scenes_keep_memory_flat():
    assert _resets_across_scenes(150) < 50.0


def test_resets_within_one_scene_keep_memory_flat():
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48)
    same_scene = [i for i, e in enumerate(env.unwrapped.episodes.episodes) if e.scene == "val_000"]
    for index in same_scene:
        env.reset(seed=index, options={"episode_index": index})
    before = _resident_mb()
    for k in range(300):
        env.reset(seed=k, options={"episode_index": same_scene[k % len(same_scene)]})
        env.step(np.zeros(2, dtype=np.float32))
    assert _resident_mb() - before < 50.0
    env.close()


def test_closing_envs_disconnects_their_clients_and_close_is_idempotent():
    ids = []
    for _ in range(30):
        env = gym.make("objnav_env:ObjNav-v0", split="val", width=32, height=24)
        env.reset(seed=0)
        ids.append(env.unwrapped.sim.client._client)
        env.close()
        env.close()
    for client in set(ids):  # pybullet reuses a freed id: one id here means none leaked
        assert not pybullet.getConnectionInfo(physicsClientId=client)["isConnected"]
