"""The policy interface shared by the expert, baselines and learned objnav_env.agents."""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym

from objnav_env.core.registry import Registry
from objnav_env.envs.objnav_env import ObjNavEnv


class Policy(Protocol):
    """Chooses actions for one env.

    Policies are built with the env they act in (``POLICIES.build(name, env=env)``),
    so privileged ones (the shortest-path expert) can read its ground truth.

    A policy whose trajectory does not depend on what perception reports (the expert)
    sets the class attribute ``perception_independent = True``; evaluation then drives
    every aggregator along one shared rollout instead of one rollout each.
    """

    def reset(self) -> None:
        """Called after every ``env.reset``."""

    def act(self, observation: dict[str, Any]) -> Any:
        """An action from the env's action space."""


POLICIES: Registry[Policy] = Registry("policy")


def unwrap(env: gym.Env) -> ObjNavEnv:
    """The innermost env (``ObjNavEnv``) under any wrappers."""
    base = env.unwrapped
    assert isinstance(base, ObjNavEnv), f"policies act in an ObjNavEnv, got {type(base).__name__}"
    return base
