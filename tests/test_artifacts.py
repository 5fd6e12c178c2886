"""Missing or corrupt artifacts (model weights, calibration files, tuned parameters, Stubborn
classifiers, PPO checkpoints) give an error that names the file and how to regenerate it."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
import torch

from objnav_env.mapping.methods.configs import MethodConfig, build_method_map
from objnav_env.perception.learned import WEIGHTS_DIR, LearnedSegmentation

TRAIN = "objnav_env.pipelines.train_perception --model seg_rgbd"
CALIBRATE = "objnav_env.pipelines.calibrate_perception --model seg_rgbd"
TUNE = "objnav_env.pipelines.tune_methods --perception noisy"
FIT = "objnav_env.pipelines.fit_stubborn"
RETRAIN = "train.py"


def _weights(tmp: Path, write: Callable[[Path], None] | None = None) -> Path:
    """A copy of the shipped seg_rgbd files in ``tmp``, then ``write`` breaks one of them."""
    for name in ("seg_rgbd.pt", "seg_rgbd.calibration.json"):
        shutil.copy(WEIGHTS_DIR / name, tmp / name)
    if write is not None:
        write(tmp)
    return tmp


def _state(**changes) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        state = torch.load(tmp / "seg_rgbd.pt", weights_only=True)
        state.update(changes)
        torch.save(state, tmp / "seg_rgbd.pt")

    return write


def _write(name: str, content: bytes | str | None) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        if content is None:
            (tmp / name).unlink()
        elif isinstance(content, bytes):
            (tmp / name).write_bytes(content)
        else:
            (tmp / name).write_text(content)

    return write


def _truncate(name: str) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        data = (tmp / name).read_bytes()
        (tmp / name).write_bytes(data[: len(data) // 2])

    return write


def _calibration(**changes) -> Callable[[Path], None]:
    def write(tmp: Path) -> None:
        data = json.loads((tmp / "seg_rgbd.calibration.json").read_text())
        data.update(changes)
        (tmp / "seg_rgbd.calibration.json").write_text(json.dumps(data))

    return write


def _load_segmentation(write: Callable[[Path], None]) -> Callable[[Path], object]:
    return lambda tmp: LearnedSegmentation(
        "seg_rgbd", folder=_weights(tmp, write)
    ).fitted_temperature()


def _tuned(text: str) -> Callable[[Path], object]:
    def load(tmp: Path) -> object:
        (tmp / "noisy.json").write_text(text)
        return build_method_map(MethodConfig("averaging"), "noisy", folder=tmp)

    return load


def _stubborn(text: str | None) -> Callable[[Path], object]:
    def load(tmp: Path) -> object:
        if text is not None:
            (tmp / "classifier.json").write_text(text)
        return build_method_map(
            MethodConfig("stubborn"), "noisy", {"classifier": str(tmp / "classifier.json")}
        )

    return load


def _ppo(
    write: Callable[[Path], None] | None, settings_only: bool = False
) -> Callable[[Path], object]:
    def load(tmp: Path) -> object:
        from objnav_env.agents.ppo.policy import (
            CHECKPOINT_DIR,
            PPOPolicy,
            required_env_options,
        )

        for suffix in (".zip", ".json"):
            shutil.copy(CHECKPOINT_DIR / f"ppo_gt{suffix}", tmp / f"ppo_gt{suffix}")
        if write is not None:
            write(tmp)
        if settings_only:
            return required_env_options(tmp / "ppo_gt.zip")
        import gymnasium as gym

        options = required_env_options(CHECKPOINT_DIR / "ppo_gt.zip")
        env = gym.make("objnav_env:ObjNav-v0", split="val", width=32, height=24, **options)
        try:
            return PPOPolicy(env, tmp / "ppo_gt.zip")
        finally:
            env.close()

    return load


# (case id, loader given a temporary folder, error type, the file named, the fix named)
ARTIFACT_CASES: list[tuple[str, Callable[[Path], object], type, str, str]] = [
    (
        "weights_missing",
        _load_segmentation(_write("seg_rgbd.pt", None)),
        FileNotFoundError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_empty",
        _load_segmentation(_write("seg_rgbd.pt", b"")),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_garbage",
        _load_segmentation(_write("seg_rgbd.pt", b"not a checkpoint")),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_truncated",
        _load_segmentation(_truncate("seg_rgbd.pt")),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_of_another_model",
        _load_segmentation(_state(architecture="rgb_segnet")),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_unknown_architecture",
        _load_segmentation(_state(architecture="resnet")),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_unknown_classes",
        _load_segmentation(_state(classes=["chair", "unicorn"])),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "weights_wrong_shapes",
        _load_segmentation(_state(widths=[4, 8, 8, 8])),
        ValueError,
        "seg_rgbd.pt",
        TRAIN,
    ),
    (
        "calibration_missing",
        _load_segmentation(_write("seg_rgbd.calibration.json", None)),
        FileNotFoundError,
        "seg_rgbd.calibration.json",
        CALIBRATE,
    ),
    (
        "calibration_not_json",
        _load_segmentation(_write("seg_rgbd.calibration.json", "{")),
        ValueError,
        "seg_rgbd.calibration.json",
        CALIBRATE,
    ),
    (
        "calibration_without_temperature",
        _load_segmentation(_write("seg_rgbd.calibration.json", "{}")),
        ValueError,
        "seg_rgbd.calibration.json",
        CALIBRATE,
    ),
    (
        "calibration_negative_temperature",
        _load_segmentation(_calibration(temperature=-2.0)),
        ValueError,
        "seg_rgbd.calibration.json",
        "finite number > 0",
    ),
    (
        "calibration_nan_temperature",
        _load_segmentation(_calibration(temperature=float("nan"))),
        ValueError,
        "seg_rgbd.calibration.json",
        "finite number > 0",
    ),
    ("tuned_not_json", _tuned("{rows"), ValueError, "noisy.json", TUNE),
    ("tuned_rows_not_object", _tuned('{"rows": [1]}'), ValueError, "noisy.json", TUNE),
    (
        "tuned_unknown_parameter",
        _tuned('{"rows": {"averaging": {"params": {"bogus": 1}}}}'),
        ValueError,
        "noisy.json",
        TUNE,
    ),
    (
        "tuned_out_of_range",
        _tuned('{"rows": {"averaging": {"params": {"max_uncertainty": -4}}}}'),
        ValueError,
        "noisy.json",
        TUNE,
    ),
    ("stubborn_classifier_missing", _stubborn(None), FileNotFoundError, "classifier.json", FIT),
    ("stubborn_classifier_not_json", _stubborn("{"), ValueError, "classifier.json", FIT),
    (
        "ppo_checkpoint_missing",
        _ppo(_write("ppo_gt.zip", None)),
        FileNotFoundError,
        "ppo_gt.zip",
        RETRAIN,
    ),
    (
        "ppo_checkpoint_garbage",
        _ppo(_write("ppo_gt.zip", b"not a zip")),
        ValueError,
        "ppo_gt.zip",
        RETRAIN,
    ),
    ("ppo_checkpoint_truncated", _ppo(_truncate("ppo_gt.zip")), ValueError, "ppo_gt.zip", RETRAIN),
    (
        "ppo_settings_missing",
        _ppo(_write("ppo_gt.json", None), settings_only=True),
        FileNotFoundError,
        "ppo_gt.json",
        RETRAIN,
    ),
    (
        "ppo_settings_not_json",
        _ppo(_write("ppo_gt.json", "{"), settings_only=True),
        ValueError,
        "ppo_gt.json",
        RETRAIN,
    ),
    (
        "ppo_settings_bad_env_options",
        _ppo(_write("ppo_gt.json", '{"env_options": 3}'), settings_only=True),
        ValueError,
        "ppo_gt.json",
        RETRAIN,
    ),
]


@pytest.mark.parametrize(
    ("load", "error", "file", "fix"),
    [c[1:] for c in ARTIFACT_CASES],
    ids=[c[0] for c in ARTIFACT_CASES],
)
def test_broken_artifact_names_the_file_and_the_fix(tmp_path, load, error, file, fix):
    with pytest.raises(error) as info:
        load(tmp_path)
    message = str(info.value)
    assert file in message and fix in message, message


def test_intact_copies_load(tmp_path):
    # The loaders above fail because of what each case breaks, not because of the copying.
    assert LearnedSegmentation("seg_rgbd", folder=_weights(tmp_path)).fitted_temperature() > 0
    assert _ppo(None)(tmp_path) is not None


def test_artifact_cases_are_many():
    assert len(ARTIFACT_CASES) >= 20
    assert len({c[0] for c in ARTIFACT_CASES}) == len(ARTIFACT_CASES)
