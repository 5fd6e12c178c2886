"""``stubborn``: per-cell evidence features judged by a naive Bayes classifier (Luo et al.).

Every cell keeps four features over the episode: how often it was seen, the cumulative
and the maximum probability of the target, and the maximum probability of any other
class. Cells whose newest label is the target are shown as the target (as ``latest``);
a Gaussian naive Bayes classifier per target category decides from the features whether
such a cell is a real target, and only those raise the found decision.

The classifier is data: ``python -m objnav_env.pipelines.fit_stubborn --perception NAME
--update-shipped`` collects the features with the shortest-path expert on 64 training episodes
and writes ``objnav_env/mapping/methods/tuned/stubborn_NAME.json``.

``stubborn_released`` is Stubborn as the paper's released code runs it: its classifier is fitted
on every observed cell (``fit_stubborn --negatives observed``, file
``stubborn_observed_NAME.json``) instead of on the cells shown as the target, and it decides by
the classifier's most probable class (posterior ≥ 0.5), with nothing tuned.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from objnav_env.core.categories import CATEGORIES
from objnav_env.mapping.methods.base import (
    MapState,
    check_range,
    register_method,
    target_columns,
    tunable,
)
from objnav_env.mapping.methods.tuning import classifier_path
from objnav_env.mapping.projection import CellObservation

#: Names of the per-cell features, in column order.
FEATURES = ("views", "cumulative_target", "max_target", "max_other")


@dataclass(frozen=True)
class GaussianNaiveBayes:
    """Two-class Gaussian naive Bayes (0 = false detection, 1 = real target).

    Attributes:
        means: (2, F) per-class feature means.
        variances: (2, F) per-class feature variances (smoothed, > 0).
        log_priors: (2,) log class priors.
    """

    means: np.ndarray
    variances: np.ndarray
    log_priors: np.ndarray

    @classmethod
    def fit(
        cls, features: np.ndarray, real: np.ndarray, var_smoothing: float = 1e-3
    ) -> GaussianNaiveBayes:
        """Fit on (N, F) features and (N,) bool labels; both classes must occur."""
        features = np.asarray(features, dtype=np.float64)
        real = np.asarray(real, dtype=bool)
        if not (real.any() and (~real).any()):
            raise ValueError("naive Bayes needs samples of both real and false detections")
        smoothing = var_smoothing * features.var(axis=0).max()
        means, variances, priors = [], [], []
        for mask in (~real, real):
            means.append(features[mask].mean(axis=0))
            variances.append(features[mask].var(axis=0) + smoothing + 1e-12)
            priors.append(mask.mean())
        return cls(np.array(means), np.array(variances), np.log(np.array(priors)))

    def probability_real(self, features: np.ndarray) -> np.ndarray:
        """(N,) posterior probability that each row of (N, F) features is a real target."""
        x = np.asarray(features, dtype=np.float64)[:, None, :]
        log_likelihood = -0.5 * (
            np.log(2 * np.pi * self.variances) + (x - self.means) ** 2 / self.variances
        ).sum(axis=2)
        joint = log_likelihood + self.log_priors
        joint -= joint.max(axis=1, keepdims=True)
        p = np.exp(joint)
        return p[:, 1] / p.sum(axis=1)

    def to_dict(self) -> dict[str, Any]:
        return {
            "means": self.means.tolist(),
            "variances": self.variances.tolist(),
            "log_priors": self.log_priors.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GaussianNaiveBayes:
        model = cls(
            *(np.asarray(data[k], dtype=np.float64) for k in ("means", "variances", "log_priors"))
        )
        if (
            model.means.shape != (2, len(FEATURES))
            or model.variances.shape != model.means.shape
            or model.log_priors.shape != (2,)
        ):
            raise ValueError("naive Bayes arrays have the wrong shapes")
        if not (
            np.all(np.isfinite(model.means))
            and np.all(model.variances > 0)
            and np.all(np.isfinite(model.log_priors))
        ):
            raise ValueError("naive Bayes arrays must be finite with positive variances")
        return model


@lru_cache(maxsize=16)
def load_classifiers(name: str) -> dict[str, GaussianNaiveBayes]:
    """The per-target-category classifiers in classifier file ``name``.

    Raises:
        FileNotFoundError / ValueError: naming the file and the command that regenerates it.
    """
    path = classifier_path(name)
    command = "python -m objnav_env.pipelines.fit_stubborn --perception NAME --update-shipped"
    fix = f"regenerate it with `{command}`"
    if not path.is_file():
        raise FileNotFoundError(f"Stubborn classifier {path} not found; {fix}")
    try:
        data = json.loads(path.read_text())
        return {
            category: GaussianNaiveBayes.from_dict(model)
            for category, model in data["categories"].items()
        }
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"Stubborn classifier {path} is corrupt ({error}); {fix}") from None


@dataclass(frozen=True)
class StubbornParams:
    """Attributes:
    classifier: classifier file (a bare name is looked up in the shipped ``tuned/`` folder).
    min_probability_real: a target cell raises the found decision when the classifier's
        posterior that it is real reaches this.
    """

    classifier: str = ""
    min_probability_real: float = tunable(0.5, 0.05, 0.99)

    def __post_init__(self) -> None:
        check_range("stubborn", "min_probability_real", self.min_probability_real, 0.0, 1.0)


@dataclass(frozen=True)
class StubbornReleasedParams:
    """Attributes:
    classifier: classifier file (a bare name is looked up in the shipped ``tuned/`` folder).
    min_probability_real: the released code's ``predict``: the more probable class (not tuned).
    """

    classifier: str = ""
    min_probability_real: float = 0.5

    def __post_init__(self) -> None:
        check_range(
            "stubborn_released", "min_probability_real", self.min_probability_real, 0.0, 1.0
        )


class StubbornRule:
    """Per-cell evidence features and a classifier on top."""

    needs_probabilities = True
    has_uncertainty = False
    #: Classifier files are ``<prefix>_<perception>.json``; the fit command that writes them.
    classifier_prefix = "stubborn"
    fit_command = "python -m objnav_env.pipelines.fit_stubborn --perception {perception}"

    @classmethod
    def classifier_file(cls, perception: str) -> Path:
        """Where the classifier fitted for ``perception`` lives: ``<prefix>_<perception>.json``
        in the shipped ``tuned/`` folder (the file may not exist)."""
        return classifier_path(f"{cls.classifier_prefix}_{perception}.json")

    @classmethod
    def perception_data(cls, perception: str, params: Mapping[str, Any]) -> dict[str, Any]:
        """The classifier fitted for ``perception`` (:meth:`classifier_file`) unless ``params``
        name one."""
        if params.get("classifier"):
            return {}
        path = cls.classifier_file(perception)
        if not path.is_file():
            raise ValueError(
                f"no Stubborn classifier for perception {perception!r} ({path}); fit one with "
                f"`{cls.fit_command.format(perception=perception)}`"
            )
        return {"classifier": path.name}

    def __init__(self, params: StubbornParams | StubbornReleasedParams) -> None:
        self.params = params
        self.features = np.zeros((0, len(FEATURES)), dtype=np.float32)
        self._model: GaussianNaiveBayes | None = None
        if params.classifier:
            load_classifiers(
                params.classifier
            )  # a missing or corrupt file fails here, at make time

    def reset(self, state: MapState) -> None:
        if self.features.shape[0] != state.size:
            self.features = np.zeros((state.size, len(FEATURES)), dtype=np.float32)
        self.features.fill(0.0)
        self._model = None
        if self.params.classifier:
            models = load_classifiers(self.params.classifier)
            category = CATEGORIES[state.target]
            if category not in models:
                raise ValueError(
                    f"Stubborn classifier {self.params.classifier} has no model for target {category!r}"
                )
            self._model = models[category]

    def update(self, cells: CellObservation, state: MapState) -> None:
        index, p = cells.cells, cells.probabilities
        columns = target_columns(cells, state.target)
        p_target = p @ columns.astype(p.dtype)  # type: ignore[operator]
        p_other = np.max(p, axis=1, where=~columns[None, :], initial=0.0)  # type: ignore[call-overload]
        f = np.take(self.features, index, axis=0)
        f[:, 0] += 1.0
        f[:, 1] += p_target
        np.maximum(f[:, 2], p_target, out=f[:, 2])
        np.maximum(f[:, 3], p_other, out=f[:, 3])
        self.features[index] = f
        is_target = cells.labels == state.target
        state.labels[index] = cells.labels
        state.target_cells[index] = is_target
        if self._model is None:  # feature collection: no found decision
            state.found_cells[index] = False
            return
        real = np.zeros(index.size, dtype=bool)
        if is_target.any():
            real[is_target] = (
                self._model.probability_real(f[is_target]) >= self.params.min_probability_real
            )
        state.found_cells[index] = real


class StubbornReleasedRule(StubbornRule):
    """Stubborn with the released code's classifier: fitted on every observed cell."""

    classifier_prefix = "stubborn_observed"
    fit_command = (
        "python -m objnav_env.pipelines.fit_stubborn --perception {perception} --negatives observed"
    )


register_method("stubborn", StubbornParams, StubbornRule)
register_method("stubborn_released", StubbornReleasedParams, StubbornReleasedRule)
