"""The method interface: per-frame cell observations in, a semantic map and a found decision out.

Every method is a :class:`MethodMap`: the shared per-cell read-outs (:class:`MapState`)
composed with one small :class:`UpdateRule`, the part that differs between methods. A
method is registered by name with its parameter dataclass (:func:`register_method`), so
``METHODS.build("hits_views", min_views=4)`` gives a ready method and unknown or
out-of-range parameters are rejected with a message that lists the allowed ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields, is_dataclass
from typing import Any, Protocol

import numpy as np

from objnav_env.core.registry import Registry
from objnav_env.core.validation import check_number
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.projection import CellObservation


@dataclass(frozen=True)
class Belief:
    """The method's target belief as (H, W) map layers (map frame, row = y).

    Attributes:
        accepted: bool, target cells the found rule accepts (its found mask): arriving
            within the found radius of one raises the found decision.
        candidate: bool, target evidence the found rule refuses so far: cells shown as the
            target but too uncertain or seen too few times, and evidence a method keeps
            below its threshold (skill fusion's goal value, latest_filtered's uncertain
            predictions). More or closer views may turn them into accepted cells.
        rejected: bool, cells the method has judged *not* the target for the rest of the
            episode (hits/views' blacklist); empty for methods without such a verdict.
        uncertainty: float32 in [0, 1], the map uncertainty (1 where unseen), or None for
            methods without one.
    """

    accepted: np.ndarray
    candidate: np.ndarray
    rejected: np.ndarray
    uncertainty: np.ndarray | None


METHODS: Registry[MethodMap] = Registry("method")


class MapState:
    """The per-cell read-outs every method maintains, as flat arrays over the grid's cells.

    Rules write these only at the cells they update, so nothing is recomputed over the
    whole map per step.

    Attributes:
        grid: the map grid.
        target: env category index of the episode's target.
        labels: (cells,) uint8 category shown per cell.
        target_cells: (cells,) bool shown as the target.
        found_cells: (cells,) bool target cells that raise the found decision.
        held_back: (cells,) bool target evidence the method does not show as the target
            (yet); with ``target_cells & ~found_cells`` it makes the belief's candidates.
        rejected_cells: (cells,) bool cells judged not the target for the episode.
        uncertainty: (cells,) float32 in [0, 1], or None for methods without one.
    """

    def __init__(self) -> None:
        self.grid: MapGrid | None = None
        self.target = -1
        self.labels = np.zeros(0, dtype=np.uint8)
        self.target_cells = np.zeros(0, dtype=bool)
        self.found_cells = np.zeros(0, dtype=bool)
        self.held_back = np.zeros(0, dtype=bool)
        self.rejected_cells = np.zeros(0, dtype=bool)
        self.uncertainty: np.ndarray | None = None

    def reset(self, grid: MapGrid, target: int, with_uncertainty: bool) -> None:
        self.grid, self.target = grid, int(target)
        if self.labels.size != grid.size:
            self.labels = np.zeros(grid.size, dtype=np.uint8)
            self.target_cells = np.zeros(grid.size, dtype=bool)
            self.found_cells = np.zeros(grid.size, dtype=bool)
            self.held_back = np.zeros(grid.size, dtype=bool)
            self.rejected_cells = np.zeros(grid.size, dtype=bool)
        for layer in (self.target_cells, self.found_cells, self.held_back, self.rejected_cells):
            layer.fill(False)
        self.labels.fill(0)
        if with_uncertainty:
            if self.uncertainty is None or self.uncertainty.size != grid.size:
                self.uncertainty = np.ones(grid.size, dtype=np.float32)
            self.uncertainty.fill(1.0)
        else:
            self.uncertainty = None

    @property
    def size(self) -> int:
        return self.labels.size


class UpdateRule(Protocol):
    """What one aggregation method does with a frame's cells.

    Attributes:
        needs_probabilities: the rule reads ``cells.probabilities`` / ``cells.uncertainty``.
        has_uncertainty: the rule maintains ``state.uncertainty``.
    """

    needs_probabilities: bool
    has_uncertainty: bool

    def reset(self, state: MapState) -> None:
        """Clear the rule's own per-cell memory (``state`` is already reset)."""

    def update(self, cells: CellObservation, state: MapState) -> None:
        """Fuse one frame: update the rule's memory and ``state`` at ``cells.cells``."""

    # Optional hooks, read by :func:`perception_data` and :attr:`MethodMap.features`:
    #   perception_data(perception: str, params: Mapping[str, Any]) -> dict[str, Any]
    #       (a staticmethod) the parameters that point the method at its data files for a
    #       perception model, e.g. Stubborn's classifier; raises ValueError, naming the
    #       command that makes the file, when it is missing.
    #   features: (cells, F) array of per-cell evidence features the rule keeps.
    #   evidence(state: MapState) -> dict[str, np.ndarray]: the rule's own per-cell memory
    #       under readable names (flat float32 arrays, e.g. hits and views, the goal's fused
    #       probability), for recordings and figures.
    #   judge_near(near: np.ndarray, state: MapState) -> None: called by the found check
    #       with the flat target cells within the found radius of the robot (a rule that
    #       judges cells only when the robot stands near them; it may clear state there).


class MethodMap:
    """An aggregation method: the shared :class:`MapState` read-outs plus one rule.

    Args:
        name: registry name (for messages and result rows).
        rule: the method's update rule.
        params: the rule's parameters (a frozen dataclass), kept for reporting.
    """

    def __init__(self, name: str, rule: UpdateRule, params: Any = None) -> None:
        self.name = name
        self.rule = rule
        self.params = params
        self.state = MapState()

    @property
    def needs_probabilities(self) -> bool:
        return self.rule.needs_probabilities

    def reset(self, grid: MapGrid, target: int) -> None:
        self.state.reset(grid, target, self.rule.has_uncertainty)
        self.rule.reset(self.state)

    def update(self, cells: CellObservation) -> None:
        if self.state.grid is None:
            raise RuntimeError(f"method {self.name!r}: call reset() before update()")
        if self.rule.needs_probabilities and cells.probabilities is None:
            raise ValueError(
                f"method {self.name!r} needs class probabilities; these cells carry labels only "
                "(use a perception model that outputs logits)"
            )
        if cells.labels is None:
            raise ValueError(
                f"method {self.name!r}: gather perception into the cells first (Projector.gather)"
            )
        self.rule.update(cells, self.state)

    @property
    def features(self) -> np.ndarray:
        """(cells, F) per-cell evidence features, for rules that keep them (Stubborn; rows in
        the map grid's flat cell order).

        Raises:
            ValueError: the method keeps none.
        """
        features = getattr(self.rule, "features", None)
        if features is None:
            raise ValueError(f"method {self.name!r} keeps no per-cell features")
        return features

    def evidence(self) -> dict[str, np.ndarray]:
        """The rule's per-cell memory as (H, W) float32 layers by name (e.g. ``hits``,
        ``views``, ``goal_probability``); empty for rules that keep none beyond the map."""
        shape = self._shape()
        evidence = getattr(self.rule, "evidence", None)
        if evidence is None:
            return {}
        return {
            name: np.asarray(layer, dtype=np.float32).reshape(shape)
            for name, layer in evidence(self.state).items()
        }

    def _shape(self) -> tuple[int, int]:
        if self.state.grid is None:
            raise RuntimeError(f"method {self.name!r}: call reset() first")
        return self.state.grid.shape

    def labels(self) -> np.ndarray:
        return self.state.labels.reshape(self._shape())

    def uncertainty(self) -> np.ndarray | None:
        u = self.state.uncertainty
        return None if u is None else u.reshape(self._shape())

    def target_mask(self) -> np.ndarray:
        return self.state.target_cells.reshape(self._shape())

    def found_mask(self) -> np.ndarray:
        return self.state.found_cells.reshape(self._shape())

    def found(self, agent_xy: tuple[float, float], radius: float) -> bool:
        assert self.state.grid is not None, "call reset() first"
        judge_near = getattr(self.rule, "judge_near", None)
        if judge_near is not None:  # a rule that judges cells when the robot is near them
            judge_near(
                self.state.grid.cells_within(self.target_mask(), agent_xy, radius), self.state
            )
        return self.state.grid.any_within(self.found_mask(), agent_xy, radius)

    def belief(self) -> Belief:
        shape, state = self._shape(), self.state
        candidate = (state.target_cells & ~state.found_cells) | state.held_back
        return Belief(
            accepted=state.found_cells.reshape(shape).copy(),
            candidate=(candidate & ~state.rejected_cells).reshape(shape),
            rejected=state.rejected_cells.reshape(shape).copy(),
            uncertainty=None
            if state.uncertainty is None
            else state.uncertainty.reshape(shape).copy(),
        )

    def __repr__(self) -> str:
        return f"MethodMap({self.name!r}, {self.params!r})"


def register_method(name: str, params_type: type, rule_type: Callable[[Any], UpdateRule]) -> None:
    """Register method ``name``: ``METHODS.build(name, **params)`` validates ``params``
    against the dataclass ``params_type`` and returns a :class:`MethodMap`."""
    assert is_dataclass(params_type), f"{params_type} must be a dataclass"
    allowed = tuple(f.name for f in fields(params_type))

    def build(**params: Any) -> MethodMap:
        unknown = sorted(set(params) - set(allowed))
        if unknown:
            known = ", ".join(allowed) if allowed else "none"
            raise ValueError(f"method {name!r}: unknown parameter(s) {unknown}; known: {known}")
        settings = params_type(**params)
        return MethodMap(name, rule_type(settings), settings)

    build.params_type = params_type  # type: ignore[attr-defined]
    build.rule_type = rule_type  # type: ignore[attr-defined]
    build.__doc__ = f"Build the {name!r} method from {params_type.__name__} fields."
    METHODS.register(name)(build)


def params_type(name: str) -> type:
    """The parameter dataclass of registered method ``name``."""
    return METHODS.get(name).params_type  # type: ignore[attr-defined]


def perception_data(name: str, perception: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """Parameters that point method ``name`` at its data files for ``perception`` (its rule's
    ``perception_data`` hook; nothing for methods without data files).

    Raises:
        ValueError: the method needs a file that is missing (the message names the command).
    """
    hook = getattr(METHODS.get(name).rule_type, "perception_data", None)  # type: ignore[attr-defined]
    return dict(hook(perception, params)) if hook is not None else {}


def tunable(default: float, low: float, high: float) -> Any:
    """A params field that the tuner searches over ``[low, high]`` (an int range for an int
    default); its value is ``default`` unless tuned or given. Read by :func:`search_space_of`."""
    kind = "int" if isinstance(default, int) and not isinstance(default, bool) else "float"
    return dataclasses.field(default=default, metadata={"search": (kind, low, high)})


def search_space_of(params_type: type) -> dict[str, tuple[str, float, float]]:
    """``{field: (kind, low, high)}`` of a params dataclass's :func:`tunable` fields."""
    return {
        f.name: f.metadata["search"]
        for f in dataclasses.fields(params_type)
        if "search" in f.metadata
    }


def check_range(method: str, field: str, value: float, low: float, high: float) -> None:
    """Raise a ValueError naming the method and field unless ``low <= value <= high`` (finite;
    :func:`~objnav_env.core.validation.check_number`)."""
    check_number(f"method {method!r}: {field}", value, low, high)


def target_columns(cells: CellObservation, target: int) -> np.ndarray:
    """(C,) bool probability columns whose class maps to env category ``target``."""
    assert cells.class_to_category is not None, "cells with probabilities carry class_to_category"
    return np.asarray(cells.class_to_category) == target


def argmax_categories(probabilities: np.ndarray, class_to_category: np.ndarray) -> np.ndarray:
    """(N,) uint8 env category of each row's most likely class."""
    return np.asarray(class_to_category, dtype=np.uint8)[np.argmax(probabilities, axis=1)]
