"""The frontier explorer: a non-privileged baseline that finds most targets with ground truth."""

from __future__ import annotations

import gymnasium as gym

from agents import POLICIES
from objnav_env.evaluation import evaluate


def test_frontier_explorer_finds_most_targets_with_ground_truth():
    env = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 300})
    policy = POLICIES.build("frontier", env=env)
    assert policy.perception_independent is False
    row, records = evaluate(env, policy, 12, {"policy": "frontier"}, progress=False)
    env.close()
    assert row["SR"] >= 60.0, row


class _MapOnlyView:
    """What a non-privileged policy may read of the env: its map, pose and settings."""

    ALLOWED = {"pose", "map_grid", "geometry", "aggregator", "config", "actions", "last_motion"}

    def __init__(self, env):
        self._env = env

    def __getattr__(self, name):
        if name not in self.ALLOWED:
            raise AssertionError(f"the frontier explorer read env.{name}")
        return getattr(self._env, name)


def test_frontier_explorer_never_reads_privileged_state():
    env = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 40})
    policy = POLICIES.build("frontier", env=env)
    policy.env = _MapOnlyView(env.unwrapped)
    observation, _ = env.reset(seed=0, options={"episode_index": 0})
    policy.reset()
    for _ in range(40):
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated:
            break
    assert info["metrics"]["path_length"] > 0.5
    env.close()
