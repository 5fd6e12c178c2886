"""Methods that fuse class distributions: ``log_odds``, ``averaging``, ``weighted_averaging``.

Each keeps a (cells, C) accumulator over the perception model's classes and shows the
most likely class per cell. The map uncertainty is the normalised entropy of the fused
distribution; with ``uncertainty_found`` a target cell raises the found decision only
while that uncertainty is below ``max_uncertainty`` (the paper's ξ).

- ``log_odds``: Bayesian update with multi-class log odds, l += log p; posterior = softmax(l).
- ``averaging``: running mean of p.
- ``weighted_averaging``: mean of p weighted per observation by 1 / u (``weighting="inverse"``,
  the paper's) or by 1 − u (``weighting="complement"``), u the pixel's normalised entropy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.mapping.methods.base import (
    MapState,
    argmax_categories,
    check_range,
    register_method,
    tunable,
)
from objnav_env.mapping.projection import CellObservation
from objnav_env.perception.calibration import normalized_entropy

#: Weight per observation as a function of its normalised entropy u.
WEIGHTINGS = ("none", "inverse", "complement")


@dataclass(frozen=True)
class UncertaintyFoundParams:
    """Attributes:
    max_uncertainty: ξ, a target cell raises the found decision only below this map uncertainty.
    uncertainty_found: apply that test (False: any target cell raises it).
    """

    max_uncertainty: float = tunable(0.4, 0.05, 0.95)
    uncertainty_found: bool = True

    def __post_init__(self) -> None:
        check_range(self._method, "max_uncertainty", self.max_uncertainty, 0.0, 1.0)
        if not isinstance(self.uncertainty_found, (bool, np.bool_)):
            raise ValueError(f"method {self._method!r}: uncertainty_found must be True or False")  # noqa: TRY004

    _method = "averaging"


@dataclass(frozen=True)
class LogOddsParams(UncertaintyFoundParams):
    """Attributes:
    min_probability: probabilities are floored here before the log, so one confident
        frame cannot veto a class forever.
    """

    max_uncertainty: float = tunable(0.4, 0.01, 0.95)  # log-odds maps reach lower uncertainties
    min_probability: float = 1e-4
    _method = "log_odds"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("log_odds", "min_probability", self.min_probability, 1e-12, 0.1)


@dataclass(frozen=True)
class AveragingParams(UncertaintyFoundParams):
    """Plain running mean."""


@dataclass(frozen=True)
class WeightedAveragingParams(UncertaintyFoundParams):
    """Attributes:
    weighting: "inverse" (w = 1/u, the paper's) or "complement" (w = 1 − u).
    min_weight_uncertainty: u is floored here for 1/u and 1 − u is floored at it, so
        weights stay finite and positive.
    """

    weighting: str = "inverse"
    min_weight_uncertainty: float = 1e-3
    _method = "weighted_averaging"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.weighting not in WEIGHTINGS[1:]:
            raise ValueError(
                f"method 'weighted_averaging': weighting must be one of {WEIGHTINGS[1:]}, got {self.weighting!r}"
            )
        check_range(
            "weighted_averaging", "min_weight_uncertainty", self.min_weight_uncertainty, 1e-9, 0.5
        )


class _ClassMemory:
    """A (cells, C) float32 buffer allocated at the first update, when C is known."""

    def __init__(self) -> None:
        self.values = np.zeros((0, 0), dtype=np.float32)
        self._clear = False

    def reset(self) -> None:
        self._clear = True

    def ensure(self, cells: int, classes: int) -> np.ndarray:
        if self.values.shape != (cells, classes):
            self.values = np.zeros((cells, classes), dtype=np.float32)
        elif self._clear:
            self.values.fill(0.0)
        self._clear = False
        return self.values


def _write(
    state: MapState, cells: CellObservation, fused: np.ndarray, params: UncertaintyFoundParams
) -> None:
    """Show the fused distribution's argmax and apply the (uncertainty) found rule."""
    index = cells.cells
    labels = argmax_categories(fused, cells.class_to_category)  # type: ignore[arg-type]
    uncertainty = normalized_entropy(fused, axis=1).astype(np.float32, copy=False)
    is_target = labels == state.target
    state.labels[index] = labels
    state.uncertainty[index] = uncertainty  # type: ignore[index]
    state.target_cells[index] = is_target
    state.found_cells[index] = (
        is_target & (uncertainty < params.max_uncertainty)
        if params.uncertainty_found
        else is_target
    )


def _goal_probability(
    distributions: np.ndarray, class_to_category: np.ndarray | None, state: MapState
) -> np.ndarray:
    """(cells,) the fused probability of the target category (its model classes summed);
    zeros before the first update."""
    if class_to_category is None or distributions.shape[0] != state.size:
        return np.zeros(state.size, dtype=np.float32)
    return distributions[:, class_to_category == state.target].sum(axis=1)


class LogOddsRule:
    """Multi-class log-odds accumulation (a naive-Bayes posterior per cell)."""

    needs_probabilities = True
    has_uncertainty = True

    def __init__(self, params: LogOddsParams) -> None:
        self.params = params
        self.log_odds = _ClassMemory()

    def reset(self, state: MapState) -> None:
        self.log_odds.reset()
        self.class_to_category: np.ndarray | None = None

    def evidence(self, state: MapState) -> dict[str, np.ndarray]:
        posterior = np.exp(self.log_odds.values)
        if posterior.size:
            posterior /= posterior.sum(axis=1, keepdims=True)
        return {"goal_probability": _goal_probability(posterior, self.class_to_category, state)}

    def update(self, cells: CellObservation, state: MapState) -> None:
        p = cells.probabilities
        self.class_to_category = cells.class_to_category
        memory = self.log_odds.ensure(state.size, p.shape[1])  # type: ignore[union-attr]
        index = cells.cells
        log_odds = np.take(memory, index, axis=0)
        log_odds += np.log(np.maximum(p, self.params.min_probability))
        log_odds -= log_odds.max(
            axis=1, keepdims=True
        )  # softmax-invariant, keeps the values bounded
        memory[index] = log_odds
        posterior = np.exp(log_odds)
        posterior /= posterior.sum(axis=1, keepdims=True)
        _write(state, cells, posterior, self.params)


class AveragingRule:
    """(Weighted) running mean of the class distributions."""

    needs_probabilities = True
    has_uncertainty = True

    def __init__(self, params: AveragingParams | WeightedAveragingParams) -> None:
        self.params = params
        self.weighting = getattr(params, "weighting", "none")
        self.weighted_sum = _ClassMemory()
        self.weight_total = np.zeros(0, dtype=np.float32)

    def reset(self, state: MapState) -> None:
        self.weighted_sum.reset()
        if self.weight_total.size != state.size:
            self.weight_total = np.zeros(state.size, dtype=np.float32)
        self.weight_total.fill(0.0)
        self.class_to_category: np.ndarray | None = None

    def evidence(self, state: MapState) -> dict[str, np.ndarray]:
        fused = self.weighted_sum.values
        if fused.shape[0] == self.weight_total.size:
            fused = fused / np.maximum(self.weight_total, 1e-12)[:, None]
        return {
            "goal_probability": _goal_probability(fused, self.class_to_category, state),
            "weight": self.weight_total,
        }

    def weights(self, uncertainty: np.ndarray) -> np.ndarray:
        """(N,) weight of each observation given its normalised entropy."""
        if self.weighting == "none":
            return np.ones_like(uncertainty)
        floor = self.params.min_weight_uncertainty  # type: ignore[union-attr]
        if self.weighting == "inverse":
            return 1.0 / np.maximum(uncertainty, floor)
        return np.maximum(1.0 - uncertainty, floor)

    def update(self, cells: CellObservation, state: MapState) -> None:
        p = cells.probabilities
        self.class_to_category = cells.class_to_category
        memory = self.weighted_sum.ensure(state.size, p.shape[1])  # type: ignore[union-attr]
        index = cells.cells
        w = self.weights(cells.uncertainty).astype(np.float32)  # type: ignore[arg-type]
        total = self.weight_total[index] + w
        fused = np.take(memory, index, axis=0)
        fused += w[:, None] * p
        memory[index] = fused
        self.weight_total[index] = total
        fused /= total[:, None]
        _write(state, cells, fused, self.params)


register_method("log_odds", LogOddsParams, LogOddsRule)
register_method("averaging", AveragingParams, AveragingRule)
register_method("weighted_averaging", WeightedAveragingParams, AveragingRule)
