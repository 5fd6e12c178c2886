"""``found_decision="policy"``: the policy raises the found decision with an extra action.

With the default ``"rule"`` the method's found rule raises it (``info["found_rule"]`` is
then ``info["found"]``); with ``"policy"`` the rule is only reported and the episode ends,
scored where the robot stands, when the policy sends the found action.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import objnav_env  # noqa: F401
from objnav_env.agents import POLICIES
from objnav_env.task.robot import FoundAction

SMALL = {"split": "val", "width": 32, "height": 24}


@pytest.mark.parametrize(
    ("kind", "space"),
    [("continuous", gym.spaces.Box(-1, 1, (3,), np.float32)), ("discrete", gym.spaces.Discrete(4))],
)
def test_policy_found_decision_adds_a_found_action(kind, space):
    env = gym.make("objnav_env:ObjNav-v0", **SMALL, action_type=kind, found_decision="policy")
    assert env.action_space == space
    assert isinstance(env.unwrapped.actions, FoundAction)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_rule_found_decision_keeps_the_action_space_and_reports_the_rule_as_found():
    env = gym.make(
        "objnav_env:ObjNav-v0", split="val", max_episode_steps=400, task={"max_steps": 400}
    )
    assert env.action_space.shape == (2,)
    policy = POLICIES.build("shortest_path", env=env)
    _, info = env.reset(seed=0, options={"episode_index": 0})
    policy.reset()
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(policy.act(None))
        assert info["found_rule"] == info["found"]
        done = terminated or truncated
    assert info["found"] and info["success"]
    env.close()


def _drive_until_the_rule_fires(env, policy, limit: int = 400) -> dict:
    for _ in range(limit):
        action = policy.act(None)
        assert env.action_space.contains(action), action
        _, _, terminated, _, info = env.step(action)
        assert not terminated, "the rule must not end a policy-decided episode"
        if info["found_rule"]:
            return info
    raise AssertionError("the expert never came within the found radius of a mapped target")


@pytest.mark.parametrize("kind", ["continuous", "discrete"])
def test_the_found_action_ends_the_episode_and_is_scored_where_the_robot_stands(kind):
    env = gym.make("objnav_env:ObjNav-v0", split="val", action_type=kind, found_decision="policy")
    policy = POLICIES.build("shortest_path", env=env)
    env.reset(seed=0, options={"episode_index": 0})
    policy.reset()
    info = _drive_until_the_rule_fires(env, policy)
    assert not info["found"] and info["success"] == 0.0
    pose = env.unwrapped.pose
    found = env.unwrapped.actions.found()
    assert (found == 3) if kind == "discrete" else np.array_equal(found, [-1.0, 0.0, 1.0])
    _, reward, terminated, truncated, info = env.step(found)
    assert terminated and not truncated
    assert info["found"] and info["success"] == 1.0 and info["found_false_positive"] == 0.0
    assert env.unwrapped.pose == pose, "the found action does not move the robot"
    assert reward > 5.0  # the success reward
    env.close()


def test_a_found_action_far_from_the_target_is_a_false_decision():
    env = gym.make("objnav_env:ObjNav-v0", split="val", found_decision="policy")
    env.reset(seed=0, options={"episode_index": 0})
    assert env.unwrapped.task.episode.geodesic_distance > 2.0
    _, _, terminated, _, info = env.step(np.array([-1.0, 0.0, 1.0], np.float32))
    assert terminated and info["found"]
    assert info["success"] == 0.0 and info["found_false_positive"] == 1.0
    env.close()


@pytest.mark.parametrize("charge", [0.0, -5.0])
def test_a_false_decision_is_charged_reward_false_found(charge):
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        found_decision="policy",
        task={"reward_false_found": charge},
    )
    env.reset(seed=0, options={"episode_index": 0})
    _, reward, _, _, info = env.step(np.array([0.0, 0.0, 0.0], np.float32))  # no decision
    assert info["reward_terms"]["false_found"] == 0.0
    _, reward, _, _, info = env.step(np.array([-1.0, 0.0, 1.0], np.float32))  # a false one
    assert info["found_false_positive"] == 1.0
    assert info["reward_terms"]["false_found"] == charge
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    env.close()
    with pytest.raises(ValueError, match="reward_false_found"):
        gym.make("objnav_env:ObjNav-v0", split="val", task={"reward_false_found": 1.0})


def test_never_raising_found_is_a_false_negative_at_the_step_limit():
    env = gym.make(
        "objnav_env:ObjNav-v0",
        **SMALL,
        found_decision="policy",
        max_episode_steps=5,
        task={"max_steps": 5},
    )
    env.reset(seed=0, options={"episode_index": 0})
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 1.0, -1.0], np.float32))
        assert not terminated
    assert truncated and info["found_false_negative"] == 1.0
    env.close()


@pytest.mark.parametrize(
    ("kind", "action"),
    [
        ("continuous", [0.5, 0.0]),
        ("continuous", [0.0, 0.0, np.nan]),
        ("continuous", "stop"),
        ("discrete", 4),
        ("discrete", -1),
        ("discrete", 1.5),
    ],
)
def test_a_bad_action_is_refused_and_changes_nothing(kind, action):
    env = gym.make("objnav_env:ObjNav-v0", **SMALL, action_type=kind, found_decision="policy")
    env.reset(seed=0, options={"episode_index": 0})
    before = (env.unwrapped.pose, env.unwrapped.steps)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    assert (env.unwrapped.pose, env.unwrapped.steps) == before
    env.close()


def test_an_unknown_found_decision_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="found_decision.*rule, policy"):
        gym.make("objnav_env:ObjNav-v0", **SMALL, found_decision="auto")
