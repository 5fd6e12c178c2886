"""Semantic perception models, chosen by name from :data:`PERCEPTIONS`."""

from __future__ import annotations

from objnav_env.perception import ground_truth as _ground_truth  # noqa: F401  (registers "gt")
from objnav_env.perception import noisy as _noisy  # noqa: F401  (registers "noisy")
from objnav_env.perception import standin as _standin  # noqa: F401  (registers "standin*")
from objnav_env.perception.base import (
    PERCEPTIONS,
    Detection,
    Perception,
    PerceptionOutput,
    provides_probabilities,
)

#: Shipped learned segmentation models (weights in ``perception/weights/``).
LEARNED_MODELS = ("seg_rgb", "seg_rgbd", "seg_rgb_indomain", "seg_rgbd_indomain", "seg_rgbd_fov58")


#: Models that run a torch network: their factories take ``threads`` (torch intra-op threads
#: per forward pass, default 1; the env's ``torch_threads`` option).
TORCH_MODELS = (*LEARNED_MODELS, "detector", "detector_indomain")


def _learned(name: str):
    def build(threads: int = 1):
        # torch is imported only when a learned model is asked for.
        from objnav_env.perception.learned import LearnedSegmentation

        return LearnedSegmentation(name, threads=threads)

    build.__doc__ = f"The shipped {name!r} segmentation model (see perception/weights/{name}.md)."
    build.provides_probabilities = True  # class metadata, read without loading the weights
    return build


for _name in LEARNED_MODELS:
    PERCEPTIONS.register(_name)(_learned(_name))


@PERCEPTIONS.register("detector")
def _detector(calibrated: bool = True, threads: int = 1):
    """Instance detections from the RGB model (the paper's Mask R-CNN role)."""
    from objnav_env.perception.detector import InstanceDetector

    return InstanceDetector(calibrated=calibrated, threads=threads)


_detector.provides_probabilities = False


@PERCEPTIONS.register("detector_indomain")
def _detector_indomain(calibrated: bool = True, threads: int = 1):
    """Instance detections from the in-domain RGB model (the no-shift regime)."""
    from objnav_env.perception.detector import InstanceDetector

    return InstanceDetector("seg_rgb_indomain", calibrated=calibrated, threads=threads)


_detector_indomain.provides_probabilities = False


__all__ = [
    "LEARNED_MODELS",
    "TORCH_MODELS",
    "PERCEPTIONS",
    "Detection",
    "Perception",
    "PerceptionOutput",
    "provides_probabilities",
]
