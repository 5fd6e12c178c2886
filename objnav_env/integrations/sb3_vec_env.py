"""An SB3 ``VecEnv`` that steps its first env in the learner's own process, the rest in workers.

SB3's ``SubprocVecEnv`` puts every env in a worker process and leaves the learner idle while
they step; with ``n`` envs on ``n`` cores that is ``n + 1`` busy processes taking turns. Here
env 0 runs in the learner process and steps *while* the workers step envs 1 … n-1, so ``n``
envs need only ``n - 1`` workers and the cores stay busy with env steps, not with process
switches: on the 2-core development machine PPO with 2 envs trains about 15 % faster than
with ``SubprocVecEnv`` (docs/performance.md).

Transitions are the same as ``make_vec_env(..., vec_env_cls=SubprocVecEnv)``'s for the same
env functions and seed: env ``i`` is seeded ``seed + i``, an ended episode resets itself with
``terminal_observation`` and ``TimeLimit.truncated`` in its info (a test compares the two).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn


class InlineSubprocVecEnv(VecEnv):
    """Env 0 in this process (a ``DummyVecEnv``), envs 1 … n-1 in a ``SubprocVecEnv``.

    Args:
        env_fns: functions that each make one env (as for SB3's vec envs).
        start_method: the workers' multiprocessing start method (``"spawn"``: safe with torch
            and OpenGL in the parent).
    """

    def __init__(
        self, env_fns: Sequence[Callable[[], gym.Env]], start_method: str | None = "spawn"
    ) -> None:
        if not env_fns:
            raise ValueError("InlineSubprocVecEnv needs at least one env function")
        self.workers = (
            SubprocVecEnv(list(env_fns[1:]), start_method=start_method)
            if len(env_fns) > 1
            else None
        )
        self.inline = DummyVecEnv([env_fns[0]])
        super().__init__(len(env_fns), self.inline.observation_space, self.inline.action_space)

    @property
    def processes(self) -> list:
        """The worker processes (env 1 onwards)."""
        return [] if self.workers is None else list(self.workers.processes)

    def _parts(self) -> list[tuple[VecEnv, int]]:
        """(vec env, index of its first env) of both parts."""
        return [(self.inline, 0)] + ([(self.workers, 1)] if self.workers is not None else [])

    def step_async(self, actions: np.ndarray) -> None:
        if self.workers is not None:
            self.workers.step_async(actions[1:])  # the workers start stepping now ...
        self.inline.step_async(actions[:1])

    def step_wait(self) -> VecEnvStepReturn:
        # ... while env 0 steps here (DummyVecEnv steps in step_wait).
        results = [self.inline.step_wait()]
        if self.workers is not None:
            results.append(self.workers.step_wait())
        observations = _concatenate([r[0] for r in results])
        rewards = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        return observations, rewards, dones, infos

    def reset(self) -> VecEnvObs:
        for part, first in self._parts():
            part._seeds = self._seeds[first : first + part.num_envs]
            part._options = self._options[first : first + part.num_envs]
        observations = [part.reset() for part, _ in self._parts()]
        self.reset_infos = [info for part, _ in self._parts() for info in part.reset_infos]
        self._reset_seeds()
        self._reset_options()
        return _concatenate(observations)

    def close(self) -> None:
        if self.workers is not None:
            self.workers.close()
        self.inline.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [image for part, _ in self._parts() for image in part.get_images()]

    def _split(self, indices: VecEnvIndices) -> list[tuple[VecEnv, list[int]]]:
        """Each part with the (local) indices of ``indices`` it holds, in order."""
        wanted = self._get_indices(indices)
        split = []
        for part, first in self._parts():
            local = [i - first for i in wanted if first <= i < first + part.num_envs]
            if local:
                split.append((part, local))
        return split

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [
            value
            for part, local in self._split(indices)
            for value in part.get_attr(attr_name, local)
        ]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for part, local in self._split(indices):
            part.set_attr(attr_name, value, local)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return [
            result
            for part, local in self._split(indices)
            for result in part.env_method(method_name, *method_args, indices=local, **method_kwargs)
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [
            flag
            for part, local in self._split(indices)
            for flag in part.env_is_wrapped(wrapper_class, local)
        ]


def _concatenate(observations: list[VecEnvObs]) -> VecEnvObs:
    """Stack the parts' batched observations (dicts of arrays, or arrays) along the env axis."""
    if isinstance(observations[0], dict):
        return {key: np.concatenate([o[key] for o in observations]) for key in observations[0]}
    return np.concatenate(observations)
