"""Bad actions are refused without touching the env; out-of-range ones are clipped.

Documented behaviour (``objnav_env.task.robot``): continuous actions must be two finite numbers,
values outside [-1, 1] are clipped; discrete actions must be one integer in {0, 1, 2}.
Anything else raises ``ValueError`` before any state changes, and the env goes on exactly
as if the call had never been made.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401

SMALL = {"split": "val", "width": 32, "height": 24}

BAD_ACTIONS: dict[str, list[tuple[str, object]]] = {
    "continuous": [
        ("nan", [math.nan, 0.0]),
        ("inf", [0.0, math.inf]),
        ("minus_inf", np.array([-np.inf, 0.0], np.float32)),
        ("three_values", [0.1, 0.2, 0.3]),
        ("one_value", [0.5]),
        ("scalar", 0.5),
        ("nested", [[0.5, 0.0]]),
        ("string", "forward"),
        ("strings", ["0.5", "x"]),
        ("none", None),
        ("dict", {"v": 1.0}),
        ("ragged", [[0.5], [0.1, 0.2]]),
    ],
    "discrete": [
        ("out_of_range", 3),
        ("negative", -1),
        ("fractional", 1.5),
        ("float_one", np.float32(1.0)),
        ("string", "1"),
        ("two_actions", [0, 1]),
        ("none", None),
        ("bool", True),
        ("ragged", [[0], [1, 2]]),
    ],
}
GOOD = {
    "continuous": [np.array([0.6, 0.3], np.float32), np.array([1.0, -0.4], np.float32)],
    "discrete": [0, 1],
}
CASES = [(kind, name, action) for kind, cases in BAD_ACTIONS.items() for name, action in cases]


def _state(env) -> tuple:
    base = env.unwrapped
    return base.pose, base.steps, base.path_length


@pytest.mark.parametrize(
    ("kind", "action"), [c[::2] for c in CASES], ids=[f"{c[0]}-{c[1]}" for c in CASES]
)
def test_bad_action_is_refused_and_changes_nothing(kind, action):
    env = gym.make("objnav_env:ObjNav-v0", **SMALL, action_type=kind)
    reference = gym.make("objnav_env:ObjNav-v0", **SMALL, action_type=kind)
    env.reset(seed=3)
    reference.reset(seed=3)
    env.step(GOOD[kind][0])
    reference.step(GOOD[kind][0])
    before = _state(env)
    with pytest.raises(ValueError, match=f"{kind} action must"):
        env.step(action)
    assert _state(env) == before
    # The env goes on exactly like one that never saw the bad call.
    ours, theirs = env.step(GOOD[kind][1]), reference.step(GOOD[kind][1])
    for key in ours[0]:
        np.testing.assert_array_equal(ours[0][key], theirs[0][key], err_msg=key)
    assert ours[1:4] == theirs[1:4]
    env.close()
    reference.close()


def test_out_of_range_continuous_actions_are_clipped():
    results = []
    for action in ([5.0, -3.0], [1.0, -1.0]):
        env = gym.make("objnav_env:ObjNav-v0", **SMALL)
        env.reset(seed=4)
        results.append(env.step(np.array(action, np.float32))[0])
        env.close()
    for key in results[0]:
        np.testing.assert_array_equal(results[0][key], results[1][key], err_msg=key)


def test_bad_action_cases_are_many():
    assert len(CASES) >= 20
