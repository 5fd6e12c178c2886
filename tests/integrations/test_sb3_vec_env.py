"""InlineSubprocVecEnv: env 0 in this process, the rest in workers, the same transitions as SB3's."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import objnav_env  # noqa: F401
from objnav_env.integrations.sb3_vec_env import InlineSubprocVecEnv
from objnav_env.sim.gl_renderer import resolve_renderer

# Episodes of 6 steps, so that a few steps cross every env's automatic reset.
ENV_KWARGS = {
    "split": "val",
    "width": 32,
    "height": 24,
    "observation": "ego_maps",
    "ego_maps": {"pixels": 16},
    "task": {"max_steps": 6},
}


def _vec(cls, n_envs: int = 3):
    return make_vec_env(
        "objnav_env:ObjNav-v0",
        n_envs=n_envs,
        seed=11,
        env_kwargs=ENV_KWARGS,
        vec_env_cls=cls,
        vec_env_kwargs={"start_method": "spawn"},
    )


def test_transitions_equal_subproc_vec_envs_including_auto_resets():
    inline, reference = _vec(InlineSubprocVecEnv), _vec(SubprocVecEnv)
    try:
        assert len(inline.processes) == 2  # env 0 runs here
        ours, theirs = inline.reset(), reference.reset()
        rng = np.random.default_rng(0)
        ended = 0
        for _ in range(8):  # past the 6-step limit: every env resets itself once
            for key in theirs:
                np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
            actions = rng.uniform(-1, 1, size=(3, 2)).astype(np.float32)
            ours, rewards, dones, infos = inline.step(actions)
            theirs, their_rewards, their_dones, their_infos = reference.step(actions)
            np.testing.assert_allclose(rewards, their_rewards)
            np.testing.assert_array_equal(dones, their_dones)
            for info, their_info in zip(infos, their_infos):
                assert (
                    info["episode_id"] == their_info["episode_id"]
                    and info["steps"] == their_info["steps"]
                )
                if "terminal_observation" in their_info:
                    ended += 1
                    np.testing.assert_array_equal(
                        info["terminal_observation"]["local"],
                        their_info["terminal_observation"]["local"],
                    )
        assert ended == 3
        assert inline.env_method("get_wrapper_attr", "renderer") == reference.env_method(
            "get_wrapper_attr", "renderer"
        )
    finally:
        inline.close()
        reference.close()


def test_attribute_access_is_routed_to_the_right_env():
    vec = _vec(InlineSubprocVecEnv)
    try:
        vec.reset()
        from stable_baselines3.common.monitor import Monitor

        assert len(vec.get_attr("spec")) == 3
        vec.set_attr("marker", 5, indices=[2])
        assert vec.get_attr("marker", indices=[2]) == [5]
        with pytest.raises(AttributeError):
            vec.get_attr("marker", indices=[0])  # set on env 2 only
        assert vec.env_is_wrapped(Monitor) == [True, True, True]
        assert (
            vec.env_method("get_wrapper_attr", "renderer", indices=[1, 2])
            == [resolve_renderer("auto")] * 2
        )
    finally:
        vec.close()
