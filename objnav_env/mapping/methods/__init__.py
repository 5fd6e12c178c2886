"""Aggregation methods, one small rule each, chosen by name from :data:`METHODS`."""

from objnav_env.mapping.methods import ground_truth as _ground_truth  # noqa: F401
from objnav_env.mapping.methods import hits_views as _hits_views  # noqa: F401
from objnav_env.mapping.methods import latest as _latest  # noqa: F401
from objnav_env.mapping.methods import probabilistic as _probabilistic  # noqa: F401
from objnav_env.mapping.methods import skill_fusion as _skill_fusion  # noqa: F401
from objnav_env.mapping.methods import stubborn as _stubborn  # noqa: F401
from objnav_env.mapping.methods.base import (
    METHODS,
    MethodMap,
    UpdateRule,
    params_type,
    register_method,
)
from objnav_env.mapping.methods.configs import MethodConfig

__all__ = ["METHODS", "MethodConfig", "MethodMap", "UpdateRule", "params_type", "register_method"]
