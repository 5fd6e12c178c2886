"""Deprecated: the aggregation methods moved to :mod:`objnav_env.mapping.methods`.

Importing this module, or one of its old submodules (``objnav_env.mapping.aggregators.base``,
``.methods``, ...), warns once and hands out the new modules. Old names resolve to the new
ones with a warning of their own: ``AGGREGATORS`` is ``METHODS``, ``MapAggregator`` is
``MethodMap``, ``MethodSpec`` is ``MethodConfig`` and ``build_aggregator`` is
``build_method_map``. The module goes in the next release.
"""

from __future__ import annotations

import importlib
import sys
import types

from objnav_env.core.deprecation import warn_renamed
from objnav_env.mapping import methods as _methods

#: Old name -> new name, for every module below.
RENAMED_NAMES = {
    "AGGREGATORS": "METHODS",
    "MapAggregator": "MethodMap",
    "Aggregator": "MethodMap",
    "MethodSpec": "MethodConfig",
    "build_aggregator": "build_method_map",
}

#: Old submodule -> its module in ``objnav_env.mapping.methods``.
RENAMED_MODULES = {
    "base": "base",
    "methods": "configs",
    "tuning": "tuning",
    "ground_truth": "ground_truth",
    "hits_views": "hits_views",
    "latest": "latest",
    "probabilistic": "probabilistic",
    "skill_fusion": "skill_fusion",
    "stubborn": "stubborn",
}


class _RenamedModule(types.ModuleType):
    """A module that forwards to its new home, warning on the names that changed."""

    def __init__(self, name: str, target: types.ModuleType) -> None:
        super().__init__(name, target.__doc__)
        self._target = target

    def __getattr__(self, attr: str) -> object:
        if attr in RENAMED_NAMES and not hasattr(self._target, attr):
            warn_renamed(
                f"{self.__name__}.{attr}", f"{self._target.__name__}.{RENAMED_NAMES[attr]}"
            )
            attr = RENAMED_NAMES[attr]
        return getattr(self._target, attr)


warn_renamed("objnav_env.mapping.aggregators", "objnav_env.mapping.methods", kind="module")
for _old, _new in RENAMED_MODULES.items():
    sys.modules[f"{__name__}.{_old}"] = _RenamedModule(
        f"{__name__}.{_old}", importlib.import_module(f"{_methods.__name__}.{_new}")
    )


def __getattr__(attr: str) -> object:
    if attr in RENAMED_MODULES:
        return sys.modules[f"{__name__}.{attr}"]
    return getattr(sys.modules[f"{__name__}.base"], attr)
