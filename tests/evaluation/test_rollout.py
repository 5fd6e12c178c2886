"""The one episode loop: what it yields, and that every consumer sees the same episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from objnav_env.agents import POLICIES
from objnav_env.evaluation import episode_record, episode_seed, rollout, run_episode


def _env():
    return gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        width=64,
        height=48,
        perception="noisy",
        method="latest",
        task={"max_steps": 40},
    )


def test_rollout_yields_the_reset_then_every_step():
    env = _env()
    policy = POLICIES.build("shortest_path", env=env)
    steps = list(rollout(env, policy, 2))
    assert [s.index for s in steps] == list(range(len(steps)))
    assert steps[0].action is None and steps[0].previous_observation is None and not steps[0].done
    assert steps[-1].done and not any(s.done for s in steps[:-1])
    for before, after in zip(steps, steps[1:]):
        assert after.previous_observation is before.observation
        assert after.info["steps"] == after.index
    assert steps[-1].info["episode_id"] == env.unwrapped.episodes.episodes[2].episode_id
    env.close()


def test_consumers_see_the_same_episode():
    env = _env()
    policy = POLICIES.build("shortest_path", env=env)
    record = run_episode(env, policy, 1)
    steps = list(rollout(env, policy, 1))
    assert episode_record(steps[-1].info) == record
    # By hand, the way the loops before rollout() were written.
    observation, info = env.reset(seed=episode_seed(1), options={"episode_index": 1})
    policy.reset()
    actions = []
    while True:
        action = policy.act(observation)
        actions.append(action)
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert info["metrics"] == steps[-1].info["metrics"]
    np.testing.assert_array_equal(np.stack(actions), np.stack([s.action for s in steps[1:]]))
    env.close()


def test_a_caller_may_choose_the_seed():
    env = _env()
    policy = POLICIES.build("shortest_path", env=env)
    a = [s.info["metrics"] for s in rollout(env, policy, 0, seed=11) if s.done]
    b = [s.info["metrics"] for s in rollout(env, policy, 0, seed=11) if s.done]
    assert a == b
    env.close()
