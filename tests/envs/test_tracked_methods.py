"""The env builds its map as evaluation does (one builder), and offers the public way to ride
more method maps along its frames."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.mapping.pipeline import TrackedMethod

SMALL = {"split": "val", "width": 64, "height": 48}


def _drive(env: gym.Env, steps: int = 6) -> None:
    env.reset(seed=7, options={"episode_index": 1})
    for _ in range(steps):
        env.step(np.array([0.5, 0.6], np.float32))


def test_ground_truth_method_maps_ground_truth_whatever_the_perception():
    noisy = gym.make("objnav_env:ObjNav-v0", perception="noisy", method="ground_truth", **SMALL)
    truth = gym.make("objnav_env:ObjNav-v0", perception="gt", method="ground_truth", **SMALL)
    for env in (noisy, truth):
        _drive(env)
    evaluation = TrackedMethod.build(MethodConfig.parse("ground_truth"), "noisy")
    assert noisy.unwrapped.main_method.stream == evaluation.stream == "ground_truth"
    assert noisy.unwrapped.main_method.perception == evaluation.perception == "gt"
    assert np.array_equal(noisy.unwrapped.method_map.labels(), truth.unwrapped.method_map.labels())
    for env in (noisy, truth):
        env.close()


def test_attached_methods_ride_along_and_match_their_own_env():
    env = gym.make("objnav_env:ObjNav-v0", perception="noisy", method="latest", **SMALL)
    averaging = TrackedMethod.build(MethodConfig.parse("averaging"), "noisy")
    env.unwrapped.attach_methods([averaging])
    assert [m.key for m in env.unwrapped.tracked_methods] == ["latest", "averaging"]
    _drive(env)
    alone = gym.make("objnav_env:ObjNav-v0", perception="noisy", method="averaging", **SMALL)
    _drive(alone)
    assert np.array_equal(averaging.map.labels(), alone.unwrapped.method_map.labels())
    assert (
        env.unwrapped.cells("labels").labels.shape == env.unwrapped.cells("calibrated").labels.shape
    )
    env.unwrapped.detach_methods()
    assert [m.key for m in env.unwrapped.tracked_methods] == ["latest"]
    env.close()
    alone.close()
