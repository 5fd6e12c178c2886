"""The same seed gives the same episode, frames and metrics in separate processes.

Each perception kind that draws random numbers or runs a network (``noisy``, a learned
``seg_rgbd`` net) is included, with the default renderer (``gl`` where it works) and with
TinyRenderer; children are started with both ``fork`` and ``spawn`` (from a fresh parent:
forking a process after torch ran multi-threaded hangs the child, a libgomp limitation).
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401

SETTINGS = {
    "gt": {"perception": "gt"},
    "noisy": {"perception": "noisy", "method": "averaging"},
    "seg_rgbd": {"perception": "seg_rgbd", "method": "weighted_averaging"},
    "gt/tiny": {"perception": "gt", "renderer": "tiny"},
    "seg_rgbd/tiny": {
        "perception": "seg_rgbd",
        "method": "weighted_averaging",
        "renderer": "tiny",
    },
}
METRICS = (
    "success",
    "spl",
    "soft_spl",
    "distance_to_goal",
    "found_false_positive",
    "found_false_negative",
)


def digest(settings: str, seeds: tuple[int, ...] = (5, 6)) -> str:
    """SHA-256 of every observation, reward and end-of-episode metric of a seeded two-episode run."""
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        width=48,
        height=36,
        task={"max_steps": 12},
        **SETTINGS[settings],
    )
    rng = np.random.default_rng(7)
    sha = hashlib.sha256()
    for seed in seeds:
        observation, _ = env.reset(seed=seed, options={"episode_index": 3})
        done = False
        while not done:
            for key in sorted(observation):
                sha.update(np.ascontiguousarray(observation[key]).tobytes())
            action = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            observation, reward, terminated, truncated, info = env.step(action)
            sha.update(np.float64(reward).tobytes())
            done = terminated or truncated
        sha.update(repr([float(info[k]) for k in METRICS]).encode())
    env.close()
    return sha.hexdigest()


def _child(queue, names: list[str]) -> None:
    queue.put({name: digest(name) for name in names})


@pytest.mark.parametrize("start_method", ["fork", "spawn"])
def test_same_seed_same_digest_in_a_child_process(start_method):
    """The child starts from a fresh parent: a process forked after torch ran multi-threaded
    inherits a broken OpenMP pool (libgomp) and hangs at its first torch call, whatever this
    package does; which tests ran before in this worker must not decide the outcome."""
    if start_method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"{start_method} is not available here")
    here = Path(__file__).resolve().parent
    script = (
        "import json, multiprocessing, sys\n"
        f"sys.path[:0] = [{str(here)!r}, {str(here.parent)!r}]\n"
        "from test_determinism import SETTINGS, _child\n"
        f"context = multiprocessing.get_context({start_method!r})\n"
        "queue = context.Queue()\n"
        "child = context.Process(target=_child, args=(queue, list(SETTINGS)))\n"
        "child.start()\n"
        "print(json.dumps(queue.get(timeout=300)))\n"
        "child.join(timeout=60)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=400, check=True
    )
    theirs = json.loads(done.stdout.strip().splitlines()[-1])
    ours = {name: digest(name) for name in SETTINGS}
    assert theirs == ours


def test_the_noise_follows_the_seed():
    # Same episode (index 3) and actions: only the noisy model's draws depend on the seed.
    assert digest("gt", seeds=(5,)) == digest("gt", seeds=(8,))
    assert digest("noisy", seeds=(5,)) != digest("noisy", seeds=(8,))


def test_ground_truth_episodes_are_the_same_whatever_the_renderer():
    # gl and TinyRenderer draw the same ids and (to a micrometre) depths: a ground-truth
    # episode takes the same poses, the same maps and the same metrics with either.
    runs = {}
    for renderer in ("tiny", "auto"):
        env = gym.make(
            "objnav_env:ObjNav-v0",
            split="val",
            renderer=renderer,
            task={"max_steps": 40},
            observation="ego_maps",
        )
        observation, _ = env.reset(seed=5, options={"episode_index": 3})
        rng = np.random.default_rng(7)
        trace, done = [], False
        while not done:
            observation, reward, terminated, truncated, info = env.step(
                rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            )
            trace.append(
                (
                    info["pose"].tobytes(),
                    observation["local"].tobytes(),
                    observation["global"].tobytes(),
                    reward,
                )
            )
            done = terminated or truncated
        runs[renderer] = (trace, [float(info[k]) for k in METRICS])
        env.close()
    assert runs["tiny"] == runs["auto"]
