"""Gymnasium environments: :class:`ObjNavEnv`, its configuration, observation types and rendering.

``ObjNavEnv`` is loaded on first use, so reading the configuration
(:mod:`objnav_env.envs.config`) does not load pybullet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from objnav_env.envs.objnav_env import ObjNavEnv


def __getattr__(name: str) -> Any:
    if name == "ObjNavEnv":
        from objnav_env.envs.objnav_env import ObjNavEnv

        return ObjNavEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ObjNavEnv"]
