"""Learned segmentation perception: shipped torch models, calibrated by temperature.

``gymnasium.make(..., perception="seg_rgbd")`` loads ``weights/seg_rgbd.pt``. The model
outputs raw logits; its fitted temperature ``weights/seg_rgbd.calibration.json`` is read
by the map pipeline only when a method asks for calibrated probabilities, so
``calibrated=False`` (T = 1) runs a model that has no calibration file yet.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch

from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.core.frame import Frame
from objnav_env.perception.base import PerceptionOutput
from objnav_env.perception.calibration import Calibration
from objnav_env.perception.networks import (
    ARCHITECTURES,
    MODELS,
    fold_batch_norms,
    to_tensors,
)

WEIGHTS_DIR = Path(__file__).parent / "weights"


def _regenerate_hint(name: str) -> str:
    return (
        f"regenerate with `python -m objnav_env.pipelines.render_frames` then "
        f"`python -m objnav_env.pipelines.train_perception --model {name} --update-shipped`"
    )


def load_model(name: str, folder: Path = WEIGHTS_DIR) -> tuple[torch.nn.Module, np.ndarray]:
    """Load a shipped model; returns it (eval mode) and its class → env category table.

    Raises:
        FileNotFoundError / ValueError: naming the weights file and how to regenerate it.
    """
    path = folder / f"{name}.pt"
    if not path.exists():
        raise FileNotFoundError(
            f"{path}: weights of perception model {name!r} not found; {_regenerate_hint(name)}"
        )
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        model = ARCHITECTURES.build(
            state["architecture"], classes=len(state["classes"]), widths=tuple(state["widths"])
        )
        model.load_state_dict(state["state_dict"])
    except Exception as error:  # torch raises many types for corrupt files
        raise ValueError(
            f"{path}: cannot load weights ({type(error).__name__}: {error}); {_regenerate_hint(name)}"
        ) from None
    expected = MODELS.get(name)
    if expected is not None and state["architecture"] != expected:
        raise ValueError(
            f"{path}: holds a {state['architecture']} network, but model {name!r} is a {expected}; "
            f"{_regenerate_hint(name)}"
        )
    unknown = [c for c in state["classes"] if c not in CATEGORY_INDEX]
    if unknown:
        raise ValueError(
            f"{path}: model classes {unknown} are not env categories; {_regenerate_hint(name)}"
        )
    return model.eval(), np.array([CATEGORY_INDEX[c] for c in state["classes"]], dtype=np.int64)


def load_temperature(name: str, folder: Path = WEIGHTS_DIR) -> float:
    """The fitted temperature of a model.

    Raises:
        FileNotFoundError / ValueError: the calibration file is missing or corrupt (naming it and
            the command that writes it; ``calibrated=False`` runs the model at T = 1 without one).
    """
    path = folder / f"{name}.calibration.json"
    if not path.exists():
        raise FileNotFoundError(
            f"{path}: model {name!r} has not been calibrated; fit its temperature with "
            f"`python -m objnav_env.pipelines.calibrate_perception --model {name} "
            "--update-shipped`, or use calibrated=False (T = 1)"
        )
    return Calibration.from_json(path).temperature


@contextmanager
def torch_threads(threads: int) -> Iterator[None]:
    """Run the block with ``threads`` torch intra-op threads, restoring the process's count
    after (switching costs microseconds; torch keeps its thread pool)."""
    previous = torch.get_num_threads()
    if previous != threads:
        torch.set_num_threads(threads)
    try:
        yield
    finally:
        if previous != threads:
            torch.set_num_threads(previous)


@contextmanager
def onednn_on() -> Iterator[None]:
    """Run the block with oneDNN (mkldnn) kernels on, restoring the caller's switch after
    (``torch.backends.mkldnn.flags`` would also reset the TF32 switch, with a warning)."""
    previous = torch.backends.mkldnn.enabled
    torch.backends.mkldnn.enabled = True
    try:
        yield
    finally:
        torch.backends.mkldnn.enabled = previous


class LearnedSegmentation:
    """A shipped segmentation network as a perception model.

    Args:
        name: model name (a file stem in ``weights/``).
        folder: where the weights live (and its calibration record).
        threads: torch intra-op threads of each forward pass. The default 1 is the safe
            count for an env worker: with torch's default (one per core) two busy workers on
            two cores slowed a step from 21 ms to 223 ms. Raise it for a single env on an
            otherwise idle machine.
    """

    provides_probabilities = True

    deterministic = True

    def __init__(self, name: str, folder: Path = WEIGHTS_DIR, threads: int = 1) -> None:
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ValueError(f"threads must be a positive integer, got {threads!r}")
        self.name = name
        self.folder = folder
        self.threads = threads
        model, self.class_to_category = load_model(name, folder)
        # Inference layout: BatchNorms folded into the convs, channels-last tensors (about
        # 1.4x faster on one CPU core than NCHW, and the class axis of the logits ends up
        # innermost, which makes the per-pixel argmax 3x cheaper).
        self.model = fold_batch_norms(model).to(memory_format=torch.channels_last)
        self._temperature: float | None = None

    @property
    def data_files(self) -> tuple[Path, Path]:
        """(weights, calibration record): the files its outputs depend on."""
        return self.folder / f"{self.name}.pt", self.folder / f"{self.name}.calibration.json"

    def fitted_temperature(self) -> float:
        """The temperature of ``<folder>/<name>.calibration.json`` (read once).

        Raises:
            FileNotFoundError / ValueError: see :func:`load_temperature`.
        """
        if self._temperature is None:
            self._temperature = load_temperature(self.name, self.folder)
        return self._temperature

    def reset(self, rng: np.random.Generator) -> None:
        del rng  # deterministic

    @torch.inference_mode()
    def logits(self, rgb: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """(B, C, H, W) float32 raw logits for (B, H, W, 3) uint8 rgb and (B, H, W) depth in metres
        (a channels-last view: the class axis is the innermost in memory)."""
        channels_last = torch.channels_last
        # Every torch op of the pass runs inside: one op left on the process's default pool
        # (one thread per core) leaves its OpenMP threads spinning after it, and two env
        # workers on two cores then stepped at 18.6 ms instead of 4.7. oneDNN stays on even
        # where a caller turned it off for its own small nets (PPO rollouts): without it this
        # network's forward took 7.7 ms a step instead of 4.7.
        with torch_threads(self.threads), onednn_on():
            rgb_t, depth_t = to_tensors(rgb, depth)
            logits = self.model(
                rgb_t.contiguous(memory_format=channels_last),
                depth_t.contiguous(memory_format=channels_last),
            )
        return logits.numpy()

    def __call__(self, frame: Frame) -> PerceptionOutput:
        logits = self.logits(frame.rgb[None], frame.depth[None])[0]
        labels = self.class_to_category[logits.argmax(axis=0)].astype(np.uint8)
        return PerceptionOutput(labels, logits, self.class_to_category)
