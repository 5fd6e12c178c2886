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
        temperature: the model's calibration temperature; probabilities are
            ``softmax(logits / temperature)`` (1.0 = uncalibrated).
        detections: instance detections of an instance-level model, else None.
    """

    labels: np.ndarray
    logits: np.ndarray | None = None
    class_to_category: np.ndarray | None = None
    temperature: float = 1.0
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
        """Semantics of one frame."""


PERCEPTION: Registry[Perception] = Registry("perception")
