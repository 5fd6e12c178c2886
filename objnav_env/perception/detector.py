"""An instance-level detector (the role Mask R-CNN plays in the paper).

It turns the RGB segmentation network into instance detections: every 8-connected
region of one furniture category in its prediction becomes an instance whose single
score is the mean (calibrated) max-probability over the region; instances below a
score threshold or a minimum area are dropped. Like Mask R-CNN it returns masks with
one confidence each and **no per-pixel class distribution**: pixels outside every kept
instance are labelled ``void`` (unknown), and methods that need probabilities
refuse it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from objnav_env.core.categories import FURNITURE_CATEGORIES, category_index
from objnav_env.core.frame import Frame
from objnav_env.perception.base import Detection, PerceptionOutput
from objnav_env.perception.calibration import softmax

_FURNITURE = np.array([category_index(c) for c in FURNITURE_CATEGORIES])


@dataclass(frozen=True)
class DetectorConfig:
    """Detection thresholds.

    Attributes:
        score_threshold: keep instances whose mean max-probability is at least this.
        min_area: smallest instance, as a fraction of the image's pixels.
    """

    score_threshold: float = 0.5
    min_area: float = 0.002

    def __post_init__(self) -> None:
        if not 0.0 <= self.score_threshold <= 1.0:
            raise ValueError(f"score_threshold must be in [0, 1], got {self.score_threshold}")
        if not 0.0 <= self.min_area < 1.0:
            raise ValueError(f"min_area must be in [0, 1), got {self.min_area}")


class InstanceDetector:
    """Instance masks with one score each, from a shipped segmentation model.

    Args:
        model: shipped segmentation model name (default the RGB-only ``seg_rgb``).
        config: thresholds.
        calibrated: use the model's fitted temperature for the scores.
        folder: where the weights live (default the shipped ones).
    """

    provides_probabilities = False

    deterministic = True

    def __init__(
        self,
        model: str = "seg_rgb",
        config: DetectorConfig = DetectorConfig(),
        calibrated: bool = True,
        folder: Path | None = None,
        threads: int = 1,
    ) -> None:
        from objnav_env.perception.learned import WEIGHTS_DIR, LearnedSegmentation

        self.segmentation = LearnedSegmentation(
            model, folder=folder or WEIGHTS_DIR, threads=threads
        )
        # The scores are part of the detector's output (a model-internal calibration),
        # so the detector reads its segmenter's temperature itself.
        self.temperature = self.segmentation.fitted_temperature() if calibrated else 1.0
        self.config = config

    @property
    def data_files(self) -> tuple[Path, ...]:
        """The files its outputs depend on: its segmenter's weights and calibration record."""
        return self.segmentation.data_files

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def fitted_temperature(self) -> float:
        return 1.0  # instance labels only: the map has no probabilities to calibrate

    def __call__(self, frame: Frame) -> PerceptionOutput:
        output = self.segmentation(frame)
        confidence = softmax(output.logits, self.temperature, axis=0).max(axis=0)
        labels = np.zeros(frame.semantic.shape, dtype=np.uint8)
        min_pixels = self.config.min_area * labels.size
        detections = []
        for category in np.intersect1d(np.unique(output.labels), _FURNITURE):
            count, components, stats, _ = cv2.connectedComponentsWithStats(
                (output.labels == category).astype(np.uint8), connectivity=8
            )
            for component in range(1, count):
                if stats[component, cv2.CC_STAT_AREA] < min_pixels:
                    continue
                mask = components == component
                score = float(confidence[mask].mean())
                if score >= self.config.score_threshold:
                    detections.append(Detection(mask, int(category), score))
                    labels[mask] = category
        return PerceptionOutput(labels=labels, detections=tuple(detections))
