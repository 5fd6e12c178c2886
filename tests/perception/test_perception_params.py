"""``perception_params`` passes a model's own options through ``gymnasium.make``."""

from __future__ import annotations

from dataclasses import asdict

import gymnasium as gym
import numpy as np

from objnav_env.perception.noisy import NoiseConfig


def _labels(**options) -> np.ndarray:
    env = gym.make("objnav_env:ObjNav-v0", split="val", width=64, height=48, **options)
    env.reset(seed=3, options={"episode_index": 0})
    labels = env.unwrapped.last_perception.labels.copy()
    env.close()
    return labels


def test_noisy_with_its_noise_switched_off_sees_ground_truth():
    quiet = _labels(perception="noisy", perception_params=asdict(NoiseConfig.disabled()))
    assert np.array_equal(quiet, _labels(perception="gt"))
    assert not np.array_equal(
        _labels(perception="noisy", perception_params={"confusion": 1.0}), quiet
    )
