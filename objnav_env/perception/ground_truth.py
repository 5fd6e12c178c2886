"""Ground-truth perception: the simulator's semantic labels, unchanged."""

from __future__ import annotations

import numpy as np

from objnav_env.core.frame import Frame
from objnav_env.perception.base import PERCEPTIONS, PerceptionOutput


@PERCEPTIONS.register("gt")
class GroundTruthPerception:
    """Returns the rendered category of every pixel (no probabilities)."""

    provides_probabilities = False

    deterministic = True

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def __call__(self, frame: Frame) -> PerceptionOutput:
        return PerceptionOutput(labels=frame.semantic)

    def fitted_temperature(self) -> float:
        return 1.0  # labels only: nothing to calibrate
