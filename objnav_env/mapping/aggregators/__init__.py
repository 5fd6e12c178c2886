"""Aggregation methods, one class each, chosen by name from :data:`AGGREGATORS`."""

from objnav_env.mapping.aggregators import ground_truth as _ground_truth  # noqa: F401
from objnav_env.mapping.aggregators.base import AGGREGATORS, Aggregator

__all__ = ["AGGREGATORS", "Aggregator"]
