"""The shipped rl_zoo3 hyperparameters cover every registered ID with SB3's PPO arguments."""

from __future__ import annotations

import inspect

import pytest
from stable_baselines3 import PPO

import objnav_env
from objnav_env.integrations.rl_zoo3 import hyperparams

# rl_zoo3 reads these itself; every other key must be a PPO argument
ZOO_KEYS = {
    "policy",
    "n_timesteps",
    "n_envs",
    "normalize",
    "env_wrapper",
    "frame_stack",
    "callback",
}


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_every_registered_id_has_ppo_hyperparameters(env_id):
    params = hyperparams[env_id]
    assert params["policy"] == "MultiInputPolicy"
    accepted = set(inspect.signature(PPO.__init__).parameters)
    assert set(params) - ZOO_KEYS <= accepted
