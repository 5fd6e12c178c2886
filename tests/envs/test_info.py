"""The env's ``info`` as other libraries read it: typed, the same keys on every step, the
metrics on every truncation whoever truncates, ``is_success``; unknown options as
``TypeError``; nothing on stdout."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import objnav_env
from objnav_env.envs.info import DICT_KEYS, METRIC_KEYS, NUMERIC_KEYS, STRING_KEYS

SMALL = {"split": "val", "width": 32, "height": 24}


def _drive(env: gym.Env, steps: int, seed: int = 0) -> list[dict]:
    _, info = env.reset(seed=seed, options={"episode_index": 0})
    infos = [info]
    actions = np.random.default_rng(seed)
    for _ in range(steps):
        *_, terminated, truncated, info = env.step(actions.uniform(-1, 1, 2).astype(np.float32))
        infos.append(info)
        if terminated or truncated:
            break
    return infos


def _check_types(info: dict) -> None:
    assert set(info) == set(STRING_KEYS) | set(NUMERIC_KEYS) | set(DICT_KEYS)
    for key in STRING_KEYS:
        assert isinstance(info[key], str), key
    for key, (shape, dtype) in NUMERIC_KEYS.items():
        value = np.asarray(info[key])
        assert (
            isinstance(info[key], (np.ndarray, np.generic))
            and value.dtype == dtype
            and value.shape == shape
        ), key
    for key in DICT_KEYS:
        assert all(isinstance(v, np.float64) for v in info[key].values()), key
    assert set(info["metrics"]) == set(METRIC_KEYS)


def test_every_info_has_the_same_typed_keys():
    env = gym.make("objnav_env:ObjNav-v0", **SMALL)
    infos = _drive(env, 4)
    for info in infos:
        _check_types(info)
    assert set(infos[0]["reward_terms"]) == set(infos[-1]["reward_terms"])
    env.close()


@pytest.mark.parametrize("limit", ["time_limit_wrapper", "task_max_steps"])
def test_truncation_carries_the_metrics_whoever_truncates(limit):
    """``gymnasium.make(max_episode_steps=3)`` (TimeLimit truncates, the env's limit is 1000)
    and ``task.max_steps=3`` (the env truncates) end the same episode with the same metrics."""
    options = (
        {"max_episode_steps": 3} if limit == "time_limit_wrapper" else {"task": {"max_steps": 3}}
    )
    env = gym.make("objnav_env:ObjNav-v0", **SMALL, **options)
    last = _drive(env, 10)[-1]
    assert last["steps"] == 3
    metrics = env.unwrapped.episode_metrics()
    assert {key: last[key] for key in METRIC_KEYS} == {key: metrics[key] for key in METRIC_KEYS}
    assert last["accepted_category"] == metrics["accepted_category"] == ""  # no decision
    assert last["decided_step"] == -1.0 and last["first_seen"] <= 3
    assert last["found_false_negative"] == 1.0 and last["is_success"] == np.False_
    env.close()
    reference = gym.make(
        "objnav_env:ObjNav-v0", **SMALL, max_episode_steps=3, task={"max_steps": 3}
    )
    assert {key: last[key] for key in METRIC_KEYS} == {
        key: _drive(reference, 10)[-1][key] for key in METRIC_KEYS
    }
    reference.close()


def test_is_success_matches_success_at_a_found_decision():
    """With ground truth and the shortest-path expert's actions the episode ends in a
    correct decision: ``is_success`` is True exactly where ``success`` is 1."""
    from objnav_env.agents import POLICIES

    env = gym.make("objnav_env:ObjNav-v0", **SMALL)
    expert = POLICIES.build("shortest_path", env=env)
    observation, info = env.reset(seed=0, options={"episode_index": 0})
    expert.reset()
    while True:
        observation, _, terminated, truncated, info = env.step(expert.act(observation))
        assert bool(info["is_success"]) == (info["success"] == 1.0)
        if terminated or truncated:
            break
    assert terminated and info["is_success"]
    env.close()


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_unknown_option_is_a_type_error_worded_like_python(env_id):
    with pytest.raises(
        TypeError, match=r"got an unexpected keyword argument 'frameskip'"
    ) as caught:
        gym.make(f"objnav_env:{env_id}", frameskip=4)
    assert isinstance(caught.value, ValueError)
    with pytest.raises(TypeError, match=r"'widht' \(did you mean 'width'\?\)"):
        gym.make(f"objnav_env:{env_id}", widht=32)


def test_creating_envs_prints_nothing_on_stdout():
    code = (
        "import gymnasium as gym, objnav_env\n"
        "envs = [gym.make('objnav_env:ObjNav-v0', split='val', width=32, height=24) for _ in range(8)]\n"
        "[env.reset(seed=i) for i, env in enumerate(envs)]\n"
        "print('made', len(envs))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert done.stdout == "made 8\n"
    assert "argv[0]" not in done.stderr and "pybullet build time" not in done.stderr
