"""Aggregation methods, one small rule each, chosen by name from :data:`AGGREGATORS`."""

from objnav_env.mapping.aggregators import ground_truth as _ground_truth  # noqa: F401
from objnav_env.mapping.aggregators import hits_views as _hits_views  # noqa: F401
from objnav_env.mapping.aggregators import latest as _latest  # noqa: F401
from objnav_env.mapping.aggregators import probabilistic as _probabilistic  # noqa: F401
from objnav_env.mapping.aggregators import skill_fusion as _skill_fusion  # noqa: F401
from objnav_env.mapping.aggregators import stubborn as _stubborn  # noqa: F401
from objnav_env.mapping.aggregators.base import (
    AGGREGATORS,
    Aggregator,
    MapAggregator,
    params_type,
)

__all__ = ["AGGREGATORS", "Aggregator", "MapAggregator", "params_type"]
