import gymnasium as gym
import pytest

import objnav_env  # noqa: F401
from objnav_env.agents import POLICIES
from objnav_env.evaluation import EvaluationRequest, evaluate, evaluate_methods
from objnav_env.mapping.methods.configs import MethodConfig


def _expert_sr(episodes: int, **kwargs) -> dict:
    env = gym.make("objnav_env:ObjNav-v0", split="val", **kwargs)
    policy = POLICIES.build("shortest_path", env=env)
    row, records = evaluate(env, policy, episodes, {"policy": "shortest_path"}, progress=False)
    env.close()
    return row


def test_expert_with_ground_truth_reaches_98_percent_on_50_val_episodes():
    row = _expert_sr(50)
    assert row["SR"] >= 98.0, row
    assert row["SPL"] >= 90.0, row


def _expert_arrival_sr(episodes: int) -> dict:
    request = EvaluationRequest(
        "ObjNav-v0", "shortest_path", "gt", [MethodConfig("ground_truth")], "val", episodes
    )
    rows, _ = evaluate_methods(request, progress=False)
    assert rows[0]["protocol"] == "arrival"  # the expert's default: the released protocol
    return rows[0]


def test_expert_with_ground_truth_reaches_98_percent_under_the_arrival_protocol():
    row = _expert_arrival_sr(50)
    assert row["SR"] >= 98.0, row


@pytest.mark.slow
def test_expert_on_all_val_episodes():
    row = _expert_sr(300)
    assert row["SR"] >= 98.0, row
    row = _expert_arrival_sr(300)
    assert row["SR"] >= 98.0, row


def test_expert_discrete_actions_reach_goals():
    row = _expert_sr(10, action_type="discrete")
    assert row["SR"] >= 90.0, row


def test_expert_never_collides_on_a_clear_path():
    env = gym.make("objnav_env:ObjNav-v0", split="val")
    policy = POLICIES.build("shortest_path", env=env)
    collisions = steps = 0
    for index in range(5):
        observation, _ = env.reset(options={"episode_index": index})
        policy.reset()
        while True:
            observation, _, terminated, truncated, info = env.step(policy.act(observation))
            collisions += info["collided"]
            steps += 1
            if terminated or truncated:
                break
    env.close()
    assert collisions <= 0.02 * steps, (collisions, steps)
