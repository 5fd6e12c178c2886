"""PPO env workers as Ray actors: the same transitions as SB3's own vec envs, and training runs."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.agents.ppo.settings import PPOSettings

ray = pytest.importorskip("ray")

ENV_KWARGS = {
    "split": "val",
    "observation": "ego_maps",
    "ego_maps": {"pixels": 16},
    "task": {"max_steps": 6},
    "width": 32,
    "height": 24,
}


@pytest.mark.slow  # Ray actors stepping beside SB3's envs: ~1-2 min of both cores (the CPU budget)
def test_transitions_match_sb3_make_vec_env(local_ray):
    from stable_baselines3.common.env_util import make_vec_env

    import objnav_env  # noqa: F401
    from objnav_env.training.ray_vec_env import RayVecEnv

    reference = make_vec_env("objnav_env:ObjNav-v0", n_envs=2, seed=5, env_kwargs=ENV_KWARGS)
    actors = RayVecEnv("objnav_env:ObjNav-v0", 2, ENV_KWARGS, seed=5)
    assert (
        actors.observation_space == reference.observation_space
        and actors.action_space == reference.action_space
    )
    ours, theirs = actors.reset(), reference.reset()
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(14):  # two episodes of 6 steps each per env: auto-resets happen
        for key in theirs:
            np.testing.assert_array_equal(ours[key], theirs[key], err_msg=key)
        actions = rng.uniform(-1, 1, size=(2, 2)).astype(np.float32)
        ours, our_rewards, our_dones, our_infos = actors.step(actions)
        theirs, rewards, dones, infos = reference.step(actions)
        np.testing.assert_array_equal(our_rewards, rewards)
        np.testing.assert_array_equal(our_dones, dones)
        for a, b in zip(our_infos, infos):
            assert a.keys() == b.keys()
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            if "terminal_observation" in b:
                ended += 1
                for key in b["terminal_observation"]:
                    np.testing.assert_array_equal(
                        a["terminal_observation"][key], b["terminal_observation"][key]
                    )
                assert a["episode"]["l"] == b["episode"]["l"]  # Monitor statistics
    assert ended >= 2
    assert actors.get_attr("steps") == reference.get_attr("steps")
    assert actors.env_method("get_wrapper_attr", "steps") == reference.env_method(
        "get_wrapper_attr", "steps"
    )
    from stable_baselines3.common.monitor import Monitor

    assert actors.env_is_wrapped(Monitor) == [True, True]
    assert all(image.shape[-1] == 3 for image in actors.get_images())
    actors.close()
    actors.close()  # idempotent
    reference.close()


@pytest.mark.slow  # Ray actors under PPO: ~1 min of both cores (the CPU budget); the Ray
# evaluation path stays in the default suite (tests/evaluation/test_distributed.py)
def test_ppo_trains_with_ray_env_workers(local_ray, tmp_path):
    from helpers import TINY_PPO as TINY
    from objnav_env.training.ppo import train

    TINY_RAY = {**TINY, "n_envs": 2, "vec_env": "ray", "total_steps": 64, "n_steps": 32}

    model = train(PPOSettings.from_dict(TINY_RAY), tmp_path, progress=False, evaluate=False)
    assert model.num_timesteps == TINY_RAY["total_steps"]
    assert (tmp_path / "latest.zip").is_file()


def test_unknown_vec_env_is_refused():
    with pytest.raises(ValueError, match="subproc, ray"):
        PPOSettings(vec_env="threads")
