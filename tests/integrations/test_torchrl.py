"""torchrl builds the env from its ID and its specs check; the shipped reader types the info."""

from __future__ import annotations

import pytest

torchrl = pytest.importorskip("torchrl")

from torchrl.envs import GymEnv
from torchrl.envs.utils import check_env_specs

from objnav_env.envs.info import NUMERIC_KEYS
from objnav_env.integrations.torchrl import make_env

SMALL = {
    "split": "val",
    "width": 32,
    "height": 24,
    "task": {"max_steps": 4},
    "max_episode_steps": 4,
}


def test_gym_env_by_id_passes_check_env_specs():
    env = GymEnv(
        "objnav_env:ObjNav-v0", **SMALL
    )  # torchrl passes frameskip and drops it on TypeError
    check_env_specs(env)
    env.close()


def test_info_reader_puts_every_numeric_key_in_the_rollout():
    env = make_env("ObjNav-v0", **SMALL)
    check_env_specs(env)
    rollout = env.rollout(6, break_when_any_done=False)
    for key in NUMERIC_KEYS:
        assert ("next", key) in rollout.keys(include_nested=True), key
    done = rollout["next", "done"].squeeze(-1)
    assert done.sum() == 1 and rollout["next", "steps"][done].item() == 4
    assert rollout["next", "found_false_negative"][done].item() == 1.0
    env.close()
