"""Named method configurations (the rows of the paper's tables) and their tuned parameters.

A :class:`MethodConfig` is one row: an aggregation method plus the two ablation switches
(calibrated probabilities, uncertainty found rule) and, for weighted averaging, the
weighting. Its :attr:`MethodConfig.key` names it in result tables and in the tuned-parameter
files ``tuned/<perception>.json`` written by ``python -m objnav_env.pipelines.tune_methods``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, fields
from functools import cache, lru_cache
from pathlib import Path
from typing import Any

from objnav_env.mapping.methods.base import (
    METHODS,
    MethodMap,
    params_type,
    perception_data,
)
from objnav_env.mapping.methods.tuning import tuned_path


@dataclass(frozen=True)
class MethodConfig:
    """One configuration of an aggregation method.

    Attributes:
        method: the method's registry name.
        calibrated: probabilities with the model's fitted temperature (False: T = 1).
            Ignored (stored as False) for methods that read labels only.
        uncertainty_found: the uncertainty found rule on or off; None means the method's
            default (on) for methods that have one, and must be None for the others.
        weighting: ``weighted_averaging`` only: "inverse" (1/u, default) or "complement" (1 − u).
    """

    method: str
    calibrated: bool = True
    uncertainty_found: bool | None = None
    weighting: str | None = None

    def __post_init__(self) -> None:
        names = {f.name for f in fields(params_type(self.method))}  # validates the name
        if self.uncertainty_found is not None and "uncertainty_found" not in names:
            raise ValueError(
                f"method {self.method!r} has no uncertainty found rule; leave uncertainty_found unset"
            )
        if self.uncertainty_found is None and "uncertainty_found" in names:
            object.__setattr__(self, "uncertainty_found", True)
        if self.weighting is not None and "weighting" not in names:
            raise ValueError(f"method {self.method!r} has no weighting option")
        if self.weighting is None and "weighting" in names:
            object.__setattr__(self, "weighting", "inverse")
        if not isinstance(self.calibrated, bool):
            raise ValueError(f"calibrated must be True or False, got {self.calibrated!r}")
        if not self.uses_probabilities:
            object.__setattr__(self, "calibrated", False)

    @property
    def uses_probabilities(self) -> bool:
        return not reads_labels_only(self.method)

    def perception_of(self, perception: str) -> str:
        """The perception this configuration runs on when ``perception`` is asked for:
        ``ground_truth`` always reads ground-truth semantics (``gt``)."""
        return "gt" if self.method == "ground_truth" else perception

    @property
    def key(self) -> str:
        """Row name, e.g. ``averaging/uncalibrated`` or ``weighted_averaging/complement``."""
        parts = [self.method]
        if self.uses_probabilities and not self.calibrated:
            parts.append("uncalibrated")
        if self.uncertainty_found is False:
            parts.append("no_uncertainty_found")
        if self.weighting not in (None, "inverse"):
            parts.append(self.weighting)
        return "/".join(parts)

    def spec_params(self) -> dict[str, Any]:
        """The parameters the spec itself fixes."""
        params: dict[str, Any] = {}
        if self.uncertainty_found is not None:
            params["uncertainty_found"] = self.uncertainty_found
        if self.weighting is not None:
            params["weighting"] = self.weighting
        return params

    @classmethod
    def parse(cls, key: str) -> MethodConfig:
        """Inverse of :attr:`key`."""
        name, *flags = key.split("/")
        known = {"uncalibrated", "no_uncertainty_found", "complement"}
        if set(flags) - known:
            raise ValueError(
                f"unknown flag(s) {sorted(set(flags) - known)} in method {key!r}; known: {sorted(known)}"
            )
        return cls(
            name,
            calibrated="uncalibrated" not in flags,
            uncertainty_found=False if "no_uncertainty_found" in flags else None,
            weighting="complement" if "complement" in flags else None,
        )


def method_name(key: str) -> str:
    """The registry name in method key ``key`` (:attr:`MethodConfig.key`), e.g.
    ``averaging`` for ``averaging/uncalibrated``."""
    return key.split("/", 1)[0]


def reads_labels_only(name: str) -> bool:
    """Whether registered method ``name`` reads labels only (asked at call time, so methods
    that a ``--plugin`` registers after import are seen too)."""
    return _reads_labels_only(METHODS.get(name))


@cache
def _reads_labels_only(builder: Any) -> bool:
    """Keyed by the registered builder: a name registered again is asked again."""
    return not builder().needs_probabilities


def label_only_methods() -> tuple[str, ...]:
    """The registered methods that read labels only (drivable by a detector or ground
    truth), in registry order, without ``ground_truth``."""
    return tuple(
        name for name in METHODS.names() if name != "ground_truth" and reads_labels_only(name)
    )


#: The rows of the paper's tables, in its order, plus the 1 − u weighting variant.
PAPER_ROWS: tuple[MethodConfig, ...] = (
    MethodConfig("ground_truth"),
    MethodConfig("latest"),
    MethodConfig("hits_views"),
    MethodConfig("skill_fusion"),
    MethodConfig("stubborn", calibrated=False),
    MethodConfig("latest_filtered"),
    MethodConfig("log_odds"),
    MethodConfig("averaging", uncertainty_found=False),
    MethodConfig("averaging", calibrated=False),
    MethodConfig("averaging"),
    MethodConfig("weighted_averaging"),
    MethodConfig("weighted_averaging", weighting="complement"),
)


def _tuned_fix(path: Path) -> str:
    perception, _, tuning = path.stem.partition(".")
    profile = f" --tuning {tuning}" if tuning else ""  # the pipeline knows whose profile it is
    options = f"--perception {perception}{profile} --update-shipped"
    return f"regenerate it with `python -m objnav_env.pipelines.tune_methods {options}`"


def _load_tuned(path: Path) -> Mapping[str, Any]:
    if not path.is_file():
        return {}
    info = path.stat()
    return _load_tuned_version(path, (info.st_mtime_ns, info.st_size))


@lru_cache(maxsize=32)
def _load_tuned_version(path: Path, stamp: tuple[int, int]) -> Mapping[str, Any]:
    del stamp  # part of the cache key only: an edited file is read again
    fix = _tuned_fix(path)
    try:
        data = json.loads(path.read_text())
        rows = data["rows"]
        if not isinstance(rows, dict) or not all(
            isinstance(r.get("params"), dict) for r in rows.values()
        ):
            raise ValueError("every row needs a params object")
        return rows
    except (ValueError, KeyError, TypeError, AttributeError) as error:
        raise ValueError(f"tuned parameters {path} are corrupt ({error}); {fix}") from None


def _tuned_entry(
    perception: str, spec: MethodConfig, folder: Path | None, tuning: str
) -> tuple[Mapping[str, Any] | None, str]:
    """``spec``'s stored row and the profile it comes from: the ``tuning`` profile's, else (a
    method without a row there) its ``shortest_path`` row; (None, "") when neither has one."""
    # A variant with other semantics may take another method's tuned values (``tuned_as``).
    like = getattr(params_type(spec.method), "tuned_as", None)
    keys = [spec.key] + ([spec.key.replace(spec.method, like, 1)] if like else [])
    for profile in dict.fromkeys((tuning, "shortest_path")):
        rows = _load_tuned(tuned_path(perception, folder, profile))
        for key in keys:
            if rows.get(key) is not None:
                return rows[key], profile
    return None, ""


def tuned_profile(
    perception: str, spec: MethodConfig, folder: Path | None = None, tuning: str = "shortest_path"
) -> str:
    """The profile ``spec``'s tuned parameters come from when ``tuning`` is asked for:
    ``tuning`` itself, ``"shortest_path"`` for a method the profile has no row for, or ``""``
    when neither has one (methods without parameters, e.g. ``latest``)."""
    return _tuned_entry(perception, spec, folder, tuning)[1]


def tuned_params(
    perception: str, spec: MethodConfig, folder: Path | None = None, tuning: str = "shortest_path"
) -> dict[str, Any]:
    """The stored tuned parameters of ``spec`` for ``perception`` ({} when none are stored).

    A method without a row in the ``search`` profile's file falls back to its
    ``shortest_path`` row.
    """
    entry, _ = _tuned_entry(perception, spec, folder, tuning)
    return dict(entry["params"]) if entry else {}


def build_method_map(
    spec: MethodConfig,
    perception: str,
    overrides: Mapping[str, Any] | None = None,
    folder: Path | None = None,
    tuning: str = "shortest_path",
) -> MethodMap:
    """The method of ``spec`` with the tuned parameters for ``perception``.

    Parameters come from, in increasing priority: the method's defaults, the tuned file of
    the ``tuning`` profile (see :data:`~objnav_env.mapping.methods.tuning.TUNINGS`), the
    spec's switches, ``overrides``.

    Raises:
        ValueError: unknown or out-of-range parameters, or a data file the method needs for
            ``perception`` is missing (e.g. Stubborn's classifier).
    """
    entry, source = _tuned_entry(perception, spec, folder, tuning)
    tuned = dict(entry["params"]) if entry else {}
    own = {**spec.spec_params(), **dict(overrides or {})}
    params = {**tuned, **own}
    params.update(perception_data(spec.method, perception, params))
    try:
        return METHODS.build(spec.method, **params)  # type: ignore[return-value]
    except ValueError as error:
        without_tuned = {k: v for k, v in params.items() if k not in tuned or k in own}
        if tuned and _builds(spec.method, without_tuned):  # the stored values are at fault
            path = tuned_path(perception, folder, source)
            raise ValueError(
                f"tuned parameters {path}, row {spec.key!r}: {error}; {_tuned_fix(path)}"
            ) from None
        raise


def _builds(method: str, params: dict[str, Any]) -> bool:
    try:
        METHODS.build(method, **params)
    except ValueError:
        return False
    return True
