"""Gymnasium environments."""

from objnav_env.envs.objnav_env import ObjNavEnv

__all__ = ["ObjNavEnv"]
