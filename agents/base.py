"""The policy interface shared by the expert, baselines and learned objnav_env.agents."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym

from objnav_env.core.registry import Registry
from objnav_env.envs.objnav_env import ObjNavEnv


class Policy:
    """Base class of every policy: chooses actions for one env.

    Policies are built with the env they act in (``POLICIES.build(name, env=env)``), so
    privileged ones (the shortest-path expert) can read its ground truth. A subclass
    implements :meth:`act` (and :meth:`reset` if it keeps episode state) and overrides only
    the hooks it needs; evaluation reads the class attributes and classmethods without
    building the policy.

    Attributes:
        perception_independent: its trajectory does not depend on what perception reports
            (the expert): evaluation then drives every method along one shared rollout instead
            of one rollout each.
        protocol: how its episodes are scored by default
            (:data:`~objnav_env.task.scoring.PROTOCOLS`): ``"until_found"`` (the env's rule) or
            ``"arrival"`` (the released shortest-path protocol; needs :attr:`knows_arrival`).
        knows_arrival: :meth:`arrived` says when it has reached its goal.
        checkpoint_kind: what ``evaluate.py --checkpoint`` names for it (e.g. "PPO checkpoint");
            "" for a policy that takes no checkpoint.
        default_checkpoint: the checkpoint it loads when none is given.
    """

    perception_independent: ClassVar[bool] = False
    protocol: ClassVar[str] = "until_found"
    knows_arrival: ClassVar[bool] = False
    checkpoint_kind: ClassVar[str] = ""
    default_checkpoint: ClassVar[str] = ""

    @classmethod
    def env_options(cls, **policy_kwargs: Any) -> dict[str, Any]:
        """``gymnasium.make`` options its env needs for these policy arguments (e.g. a PPO
        checkpoint's observation); none by default."""
        del policy_kwargs
        return {}

    @classmethod
    def checkpoint_for(cls, perception: str, method: str, tuning: str) -> str:
        """The checkpoint it loads for a results row of ``perception`` / ``method`` /
        ``tuning`` when none is given: :attr:`default_checkpoint` unless it depends on them."""
        del perception, method, tuning
        return cls.default_checkpoint

    @classmethod
    def checkpoint_file(cls, checkpoint: str) -> Path | None:
        """The file a checkpoint name or path loads (what a resumed evaluation fingerprints);
        None for a policy without checkpoints or a name that names no file."""
        del checkpoint
        return None

    @classmethod
    def check_checkpoint(cls, path: Path) -> None:
        """Refuse a checkpoint file that is not safe to load, before a command starts its run
        (``evaluate.py`` calls it for every row's :meth:`checkpoint_file`); nothing to check
        by default.

        Raises:
            UnsafeInputError: the file breaks a cap or holds more than data.
        """
        del path

    def seed(self, seed: int) -> None:
        """Called before every episode with its reset seed, so that a policy that draws
        random numbers (e.g. a PPO checkpoint that samples its actions) draws the same ones
        whenever the episode is run; nothing to seed by default."""
        del seed

    def reset(self) -> None:
        """Called after every ``env.reset``; nothing to forget by default."""

    def act(self, observation: dict[str, Any]) -> Any:
        """An action from the env's action space."""
        raise NotImplementedError(f"{type(self).__name__} must implement act()")

    def arrived(self) -> bool:
        """Whether it has reached its goal (policies with :attr:`knows_arrival`)."""
        raise NotImplementedError(f"{type(self).__name__} does not know when it has arrived")

    def episode_summary(self) -> dict[str, Any]:
        """Counts to add to the episode's record when it ends (e.g. candidates verified)."""
        return {}


class PolicyRegistry(Registry[Policy]):
    """The policy registry: only :class:`Policy` subclasses may register, so that every hook
    evaluation reads has its documented default."""

    def register(self, name: str):  # type: ignore[override]
        register = super().register(name)

        def decorator(factory: type[Policy]) -> type[Policy]:
            if not (isinstance(factory, type) and issubclass(factory, Policy)):
                raise TypeError(
                    f"policy {name!r} must be a subclass of objnav_env.agents.base.Policy, got {factory!r}"
                )
            return register(factory)  # type: ignore[return-value]

        return decorator


POLICIES: PolicyRegistry = PolicyRegistry("policy")


def unwrap(env: gym.Env) -> ObjNavEnv:
    """The innermost env (``ObjNavEnv``) under any wrappers."""
    base = env.unwrapped
    assert isinstance(base, ObjNavEnv), f"policies act in an ObjNavEnv, got {type(base).__name__}"
    return base
