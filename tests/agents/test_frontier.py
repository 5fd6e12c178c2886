"""The frontier explorer: a non-privileged baseline that finds most targets with ground truth."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from objnav_env.agents import POLICIES
from objnav_env.envs import ObjNavEnv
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

    ALLOWED = {"pose", "map_grid", "geometry", "method_map", "config", "actions", "last_motion"}

    def __init__(self, env):
        self._env = env

    def __getattr__(self, name):
        if name not in self.ALLOWED:
            raise AssertionError(f"the frontier explorer read env.{name}")
        return getattr(self._env, name)

    def planner_view(self, with_belief=False):
        # The env's own accessor, reading through this guarded view.
        return ObjNavEnv.planner_view(self, with_belief)


@pytest.mark.parametrize("name", ["frontier", "frontier_verify"])
def test_frontier_explorers_never_read_privileged_state(name):
    env = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 40})
    policy = POLICIES.build(name, env=env)
    policy.env = _MapOnlyView(env.unwrapped)
    observation, _ = env.reset(seed=0, options={"episode_index": 0})
    policy.reset()
    for _ in range(40):
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated:
            break
    assert info["metrics"]["path_length"] > 0.5
    env.close()


def test_frontier_hint_in_the_observation_is_the_explorers_plan():
    """A policy that reads only the ``task`` vector's hint reproduces the explorer's actions."""
    import numpy as np

    from objnav_env.agents import control
    from objnav_env.envs.observations import TASK_VECTOR_SIZE

    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        observation="ego_maps",
        ego_maps={"pixels": 32, "frontier_hint": True},
    )
    assert env.observation_space["task"].shape == (TASK_VECTOR_SIZE + 6,)
    teacher = POLICIES.build("frontier", env=env)
    base = env.unwrapped
    robot = base.config.robot
    turn = np.deg2rad(robot.max_angular_speed_deg * robot.step_duration)
    observation, _ = env.reset(seed=0, options={"episode_index": 3})
    teacher.reset()
    driven = 0
    for _ in range(80):
        hint = observation["task"][TASK_VECTOR_SIZE:]
        if hint[1] == 0:
            from_hint = control.command(base.actions, robot, turn, 0.0)
        else:
            bearing = float(np.arctan2(hint[3], hint[2]))
            distance = float(hint[4]) * teacher.planner.config.lookahead
            forward = abs(bearing) < teacher.tolerance
            from_hint = control.command(base.actions, robot, bearing, distance if forward else 0.0)
            driven += forward
        action = teacher.act(observation)
        np.testing.assert_allclose(from_hint, action, atol=1e-5)
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert driven > 10
    env.close()


def test_with_ground_truth_the_verifying_explorer_acts_like_the_plain_one():
    """Ground truth leaves no candidates: every shown target cell is accepted."""
    env = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 80})
    plain, verifying = (
        POLICIES.build("frontier", env=env),
        POLICIES.build("frontier_verify", env=env),
    )
    observation, _ = env.reset(seed=0, options={"episode_index": 1})
    plain.reset(), verifying.reset()
    for _ in range(80):
        action = plain.act(observation)
        np.testing.assert_allclose(verifying.act(observation), action)
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()


def test_belief_hint_follows_the_verifying_planner():
    from objnav_env.envs.observations import BELIEF_HINT_SIZE, TASK_VECTOR_SIZE

    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception="noisy",
        method="weighted_averaging",
        observation="ego_maps",
        ego_maps={"pixels": 32, "frontier_hint": True, "belief": True},
        task={"max_steps": 60},
    )
    assert env.observation_space["task"].shape == (TASK_VECTOR_SIZE + BELIEF_HINT_SIZE,)
    assert env.observation_space["local"].shape == (6, 32, 32)
    teacher = POLICIES.build("frontier_verify", env=env)
    observation, _ = env.reset(seed=0, options={"episode_index": 2})
    teacher.reset()
    for _ in range(60):
        hint = observation["task"][TASK_VECTOR_SIZE:]
        action = teacher.act(observation)
        plan = teacher.last_plan
        assert (
            hint[0] == plan.look_around
            and hint[1] == (plan.waypoint is not None)
            and hint[6] == plan.verifying
        )
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
