"""The perception interface: a camera frame in, per-pixel semantics out."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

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


PERCEPTION: Registry[Perception] = Registry("perception")
