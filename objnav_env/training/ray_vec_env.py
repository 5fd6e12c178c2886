"""An SB3 ``VecEnv`` whose envs live in Ray actors: PPO training with env workers on a cluster.

``RayVecEnv("objnav_env:ObjNav-v0", n_envs=8, env_kwargs=..., seed=0)`` behaves like SB3's
``make_vec_env(..., vec_env_cls=SubprocVecEnv)``: each env is wrapped in a ``Monitor``, its
action space is seeded with ``seed + rank``, the first reset is seeded with ``seed + rank``,
and an ended episode resets itself, leaving ``terminal_observation`` and
``TimeLimit.truncated`` in its info. The learner stays in the driver; only actions,
observations and infos cross the network. ``train.py --vec-env ray [--ray-address ADDR]``
uses it.

Registering the env IDs on workers: a worker runs ``gymnasium.make(env_id)``, and an ID
written ``"objnav_env:ObjNav-v0"`` imports ``objnav_env`` (which registers its IDs) in that
worker first; a bare ``"ObjNav-v0"`` is only known where ``objnav_env`` was imported, so the
actor imports it itself. Ray needs ``objnav_env`` installed on every node (or a
``runtime_env``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from objnav_env.evaluation.distributed import init_ray


class EnvWorker:
    """One env in a Ray actor (also usable in-process, which the tests use to compare)."""

    def __init__(
        self, env_id: str, env_kwargs: dict[str, Any], rank: int, seed: int | None
    ) -> None:
        from stable_baselines3.common.monitor import Monitor

        import objnav_env  # noqa: F401  (registers the IDs in this worker)

        kwargs = {"render_mode": "rgb_array", **env_kwargs}
        self.env = Monitor(gym.make(env_id, **kwargs))
        if seed is not None:
            self.env.action_space.seed(seed + rank)

    def spaces(self) -> tuple[gym.Space, gym.Space]:
        return self.env.observation_space, self.env.action_space

    def reset(self, seed: int | None, options: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=seed, options=options or None)

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, dict[str, Any], dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        done = terminated or truncated
        info["TimeLimit.truncated"] = truncated and not terminated
        reset_info: dict[str, Any] = {}
        if done:
            info["terminal_observation"] = observation
            observation, reset_info = self.env.reset()
        return observation, float(reward), bool(done), info, reset_info

    def get_attr(self, name: str) -> Any:
        return self.env.get_wrapper_attr(name)

    def set_attr(self, name: str, value: Any) -> None:
        setattr(self.env.unwrapped if hasattr(self.env.unwrapped, name) else self.env, name, value)

    def call(self, method: str, args: tuple, kwargs: dict[str, Any]) -> Any:
        return self.env.get_wrapper_attr(method)(*args, **kwargs)

    def is_wrapped(self, wrapper_class: type) -> bool:
        env: gym.Env = self.env
        while isinstance(env, gym.Wrapper):
            if isinstance(env, wrapper_class):
                return True
            env = env.env
        return False

    def render(self) -> np.ndarray | None:
        return self.env.render()

    def close(self) -> None:
        self.env.close()


def _stack(observations: Sequence[Any], space: gym.Space) -> VecEnvObs:
    if isinstance(space, gym.spaces.Dict):
        return {key: np.stack([o[key] for o in observations]) for key in space.spaces}
    return np.stack(observations)


class RayVecEnv(VecEnv):
    """``n_envs`` envs, each in its own Ray actor.

    Args:
        env_id: a registered Gymnasium ID (``"objnav_env:ObjNav-v0"``).
        n_envs: number of env actors.
        env_kwargs: ``gymnasium.make`` options of every env.
        seed: seeds the first resets and the action spaces (``seed + rank``), like SB3's
            ``make_vec_env``.
        address: Ray cluster address; None starts (or reuses) a local Ray.
        cpus_per_env: CPUs Ray reserves per env actor.
    """

    def __init__(
        self,
        env_id: str,
        n_envs: int,
        env_kwargs: dict[str, Any] | None = None,
        seed: int | None = None,
        address: str | None = None,
        cpus_per_env: float = 1.0,
    ) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs}")
        self._ray = init_ray(address)
        actor = self._ray.remote(num_cpus=cpus_per_env)(EnvWorker)
        self.workers = [
            actor.remote(env_id, dict(env_kwargs or {}), rank, seed) for rank in range(n_envs)
        ]
        observation_space, action_space = self._ray.get(self.workers[0].spaces.remote())
        super().__init__(n_envs, observation_space, action_space)
        if seed is not None:
            self.seed(seed)
        self._pending: list[Any] = []
        self.closed = False

    def reset(self) -> VecEnvObs:
        calls = [
            w.reset.remote(self._seeds[i], self._options[i]) for i, w in enumerate(self.workers)
        ]
        observations, infos = zip(*self._ray.get(calls))
        self.reset_infos = list(infos)
        self._reset_seeds()
        self._reset_options()
        return _stack(observations, self.observation_space)

    def step_async(self, actions: np.ndarray) -> None:
        self._pending = [w.step.remote(action) for w, action in zip(self.workers, actions)]

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, dones, infos, reset_infos = zip(*self._ray.get(self._pending))
        self._pending = []
        self.reset_infos = list(reset_infos)
        return (
            _stack(observations, self.observation_space),
            np.array(rewards, np.float32),
            np.array(dones),
            list(infos),
        )

    def close(self) -> None:
        if self.closed:
            return
        self._ray.get([w.close.remote() for w in self.workers])
        for worker in self.workers:
            self._ray.kill(worker)
        self.closed = True

    def get_images(self) -> Sequence[np.ndarray | None]:
        return self._ray.get([w.render.remote() for w in self.workers])

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._ray.get(
            [self.workers[i].get_attr.remote(attr_name) for i in self._get_indices(indices)]
        )

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._ray.get(
            [self.workers[i].set_attr.remote(attr_name, value) for i in self._get_indices(indices)]
        )

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        calls = [
            self.workers[i].call.remote(method_name, method_args, method_kwargs)
            for i in self._get_indices(indices)
        ]
        return self._ray.get(calls)

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return self._ray.get(
            [self.workers[i].is_wrapped.remote(wrapper_class) for i in self._get_indices(indices)]
        )
