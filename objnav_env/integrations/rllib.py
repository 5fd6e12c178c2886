"""RLlib: train on many machines with Ray's own RL library.

:func:`register` names the env for RLlib (``ray.tune.registry.register_env``); every env
runner (a Ray actor, on any node of the cluster) then builds its envs with
:func:`make_env` from the ``env_config`` dict: ``env_id`` (default ``ObjNav-v0``) plus env
options (``gymnasium.make`` keywords). :func:`ppo_config` is a small PPO configuration for
the ego-map observation, flattened for RLlib's default MLP (a CNN needs a custom RLModule).

Example (a local Ray; on a cluster ``ray.init(address="auto")`` after ``ray start``)::

    import ray
    from objnav_env.integrations.rllib import ppo_config

    ray.init()
    algo = ppo_config(num_env_runners=2).build_algo()
    for _ in range(10):
        print(algo.train()["env_runners"]["episode_return_mean"])
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from objnav_env.envs.config import horizon_option
from objnav_env.integrations import registered_name

if TYPE_CHECKING:
    from ray.rllib.algorithms.ppo import PPOConfig

#: The name :func:`register` gives the env in Ray's registry.
ENV_NAME = "objnav_env"

#: Env options of :func:`ppo_config`: ego-centric map crops (32 px), the frontier hint and a
#: 500-step horizon, the CPU settings of ``agents/ppo``.
DEFAULT_ENV_CONFIG: dict[str, Any] = {
    "env_id": "ObjNav-v0",
    "observation": "ego_maps",
    "ego_maps": {"pixels": 32, "frontier_hint": True},
    "task": {"max_steps": 500},
}


def make_env(env_config: Mapping[str, Any]) -> gym.Env:
    """An env from RLlib's ``env_config``: ``env_id`` (a registered ID, default
    ``ObjNav-v0``) and env options; the horizon follows ``task.max_steps`` if given."""
    import objnav_env  # noqa: F401 - registers the IDs in this (env runner's) process

    options = {key: value for key, value in dict(env_config).items() if key != "env_id"}
    name = registered_name(str(env_config.get("env_id", "ObjNav-v0")))
    return gym.make(name, **options, **horizon_option(dict(options.get("task") or {})))


def register(name: str = ENV_NAME) -> str:
    """Register :func:`make_env` with Ray under ``name`` (call in the driver); returns ``name``."""
    from ray.tune.registry import register_env

    register_env(name, make_env)
    return name


def ppo_config(
    env_config: Mapping[str, Any] | None = None,
    num_env_runners: int = 1,
    envs_per_env_runner: int = 1,
    train_batch_size: int = 2000,
    minibatch_size: int = 256,
    num_epochs: int = 4,
    seed: int = 0,
) -> PPOConfig:
    """An RLlib PPO configuration on the registered env (registers it).

    Args:
        env_config: env options and ``env_id`` (default :data:`DEFAULT_ENV_CONFIG`).
        num_env_runners: Ray actors that step envs (0 = the driver steps them).
        envs_per_env_runner: envs each runner steps (a gymnasium vector env).
        train_batch_size: env steps per training iteration, over all runners.
        minibatch_size: SGD minibatch, steps.
        num_epochs: SGD passes over each batch.
        seed: seeds the runners' envs and the networks.
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.connectors.env_to_module import FlattenObservations

    return (
        PPOConfig()
        .environment(
            register(), env_config=dict(DEFAULT_ENV_CONFIG if env_config is None else env_config)
        )
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=envs_per_env_runner,
            env_to_module_connector=lambda env, spaces=None, device=None: FlattenObservations(),
        )
        .training(
            train_batch_size=train_batch_size, minibatch_size=minibatch_size, num_epochs=num_epochs
        )
        .debugging(seed=seed)
    )
