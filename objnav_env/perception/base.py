"""The perception interface: a camera frame in, per-pixel semantics out."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Protocol, runtime_checkable

import numpy as np

from objnav_env.core.frame import Frame
from objnav_env.core.registry import Registry


@dataclass(frozen=True)
class Detection:
    """One detected object instance.

    Attributes:
        mask: (H, W) bool pixels of the instance.
        category: env category index.
        score: the detector's single confidence in [0, 1] (no per-pixel distribution).
    """

    mask: np.ndarray
    category: int
    score: float


@dataclass(frozen=True)
class PerceptionOutput:
    """What a perception model says about one frame.

    Attributes:
        labels: (H, W) uint8 predicted env category index per pixel
            (:data:`objnav_env.core.categories.CATEGORIES`).
        logits: (C, H, W) float32 over the model's own C classes, or None for
            label-only models (ground truth, detectors).
        class_to_category: (C,) int env category index of each model class, or None.
        detections: instance detections of an instance-level model, else None.
    """

    labels: np.ndarray
    logits: np.ndarray | None = None
    class_to_category: np.ndarray | None = None
    detections: tuple[Detection, ...] | None = None


class Perception(Protocol):
    """A semantic perception model.

    Attributes:
        provides_probabilities: whether outputs carry per-pixel logits.
        deterministic: the same frame always gives the same output (no random draws),
            so the env may reuse the output when a pose repeats exactly.
    """

    provides_probabilities: bool
    deterministic: bool

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode; stochastic models draw from ``rng`` only."""

    def __call__(self, frame: Frame) -> PerceptionOutput:
        """Semantics of one frame (raw logits: calibration is the map pipeline's step)."""

    def fitted_temperature(self) -> float:
        """The temperature fitted for this model on labelled target-domain frames
        (1.0 for models that ship no calibration). Read only by the map pipeline when a
        method asks for calibrated probabilities (see :mod:`objnav_env.mapping.pipeline`).

        Raises:
            FileNotFoundError / ValueError: the calibration record is missing or corrupt.
        """


@runtime_checkable
class GoalConditioned(Protocol):
    """A perception model whose errors are drawn relative to the episode's goal category (a
    stand-in that models how often a look-alike of the goal is taken for it). The map pipeline
    tells it the goal after :meth:`Perception.reset`; a model without this method never learns
    it, as a network does not."""

    def set_goal(self, category: int) -> None:
        """The episode's goal category (an env category index)."""


PERCEPTIONS: Registry[Perception] = Registry("perception")


def provides_probabilities(name: str) -> bool:
    """Whether perception model ``name`` outputs class probabilities, read from its registered
    factory's ``provides_probabilities`` (class metadata: no weights are loaded). A factory
    that does not declare it (a plug-in function) is built and asked.

    Raises:
        ValueError: an unknown name.
    """
    declared = getattr(PERCEPTIONS.get(name), "provides_probabilities", None)
    if isinstance(declared, bool):
        return declared
    return bool(build_perception(name).provides_probabilities)


def build_perception(
    name: str, params: Mapping[str, Any] | None = None, threads: int | None = None
) -> Perception:
    """The registered perception model ``name`` with its options.

    Args:
        name: a :data:`PERCEPTIONS` name.
        params: the model's own options (``gymnasium.make(..., perception_params=...)``): the
            fields of its ``params_type`` dataclass (``noisy``: :class:`~objnav_env.perception.noisy.NoiseConfig`).
        threads: torch threads of a learned model's forward pass (ignored by the others).

    Raises:
        ValueError: an unknown name, or options the model does not have (naming those it has).
    """
    factory = PERCEPTIONS.get(name)
    params_type = getattr(
        factory, "params_type", None
    )  # the class attribute models with options declare
    params = dict(params or {})
    kwargs: dict[str, Any] = {}
    if params:
        if params_type is None:
            raise ValueError(
                f"perception {name!r} takes no perception_params, got {sorted(params)}"
            )
        known = {f.name for f in fields(params_type)}
        unknown = sorted(set(params) - known)
        if unknown:
            raise ValueError(
                f"perception {name!r}: unknown perception_params {unknown}; known: {', '.join(sorted(known))}"
            )
        kwargs["config"] = params_type(**params)
    if threads is not None and "threads" in inspect.signature(factory).parameters:
        kwargs["threads"] = threads
    return factory(**kwargs)
