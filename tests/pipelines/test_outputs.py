"""A command writes only where it is told: shipped files change only with ``--update-shipped``,
and a frame set too small for one batch is refused with a message that says so."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import numpy as np
import pytest

from objnav_env.perception.learned import WEIGHTS_DIR
from objnav_env.pipelines._outputs import RESULTS_DIR, output_path
from objnav_env.pipelines.render_frames import FrameSet


def _frames(folder: Path, count: int, seed: int = 0) -> Path:
    """Random labelled frames (128×96, depth 0.5–5 m) as the calib, test and train sets."""
    rng = np.random.default_rng(seed)
    frames = FrameSet(
        rng.integers(0, 256, (count, 96, 128, 3), dtype=np.uint8),
        rng.integers(500, 5000, (count, 96, 128), dtype=np.uint16),
        rng.integers(0, 18, (count, 96, 128), dtype=np.uint8),
    )
    for name in ("train", "calib", "test"):
        frames.save(folder / f"{name}.npz")
    return folder


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in folder.iterdir() if path.is_file()}


@pytest.fixture
def shipped_weights():
    """The shipped weights folder's files; restored (and the test failed) if a test changed them."""
    before = _snapshot(WEIGHTS_DIR)
    yield WEIGHTS_DIR
    after = _snapshot(WEIGHTS_DIR)
    names = before.keys() | after.keys()
    changed = sorted(name for name in names if before.get(name) != after.get(name))
    for name in changed:
        if name in before:
            (WEIGHTS_DIR / name).write_bytes(before[name])
        else:
            (WEIGHTS_DIR / name).unlink()
    assert not changed, f"the command changed shipped files {changed}"


def test_output_path_writes_shipped_files_only_when_asked():
    parser = argparse.ArgumentParser()
    shipped, default, mine = Path("shipped.json"), RESULTS_DIR / "x.json", Path("mine.json")
    assert output_path(parser, None, False, shipped, default) == default
    assert output_path(parser, mine, False, shipped, default) == mine
    assert output_path(parser, None, True, shipped, default) == shipped
    with pytest.raises(SystemExit):
        output_path(parser, mine, True, shipped, default)


def test_calibrate_writes_beside_the_report_by_default(tmp_path, shipped_weights):
    from objnav_env.pipelines.calibrate_perception import main

    report = tmp_path / "report" / "calibration_seg_rgbd.json"
    frames = _frames(tmp_path / "frames", 4)
    main(["--model", "seg_rgbd", "--frames", str(frames), "--report", str(report)])
    assert report.is_file() and report.with_suffix(".png").is_file()
    assert (report.parent / "seg_rgbd.calibration.json").is_file()
    assert "# seg_rgbd" in (report.parent / "seg_rgbd.md").read_text()


def test_calibrate_update_shipped_writes_beside_the_weights(tmp_path, shipped_weights):
    from objnav_env.pipelines.calibrate_perception import main

    weights = tmp_path / "weights"
    weights.mkdir()
    for name in ("seg_rgbd.pt", "seg_rgbd.train.json"):
        shutil.copy(WEIGHTS_DIR / name, weights / name)
    main(
        [
            "--model",
            "seg_rgbd",
            "--frames",
            str(_frames(tmp_path / "frames", 4)),
            "--report",
            str(tmp_path / "report.json"),
            "--weights",
            str(weights),
            "--update-shipped",
        ]
    )
    assert (weights / "seg_rgbd.calibration.json").is_file() and (weights / "seg_rgbd.md").is_file()
    assert not (tmp_path / "seg_rgbd.calibration.json").exists()


def test_train_perception_refuses_fewer_frames_than_one_batch(tmp_path, monkeypatch, capsys):
    from objnav_env.pipelines.train_perception import TrainConfig, main, train

    monkeypatch.chdir(tmp_path)
    frames = _frames(tmp_path / "frames", 3)
    message = r"3 training frames make no batch of 16.*--batch-size to at most 3"
    with pytest.raises(ValueError, match=message):
        train(TrainConfig(widths=(4, 8, 8, 8)), frames, tmp_path / "out")
    with pytest.raises(SystemExit) as done:
        main(["--frames", str(frames), "--out", str(tmp_path / "out")])
    assert done.value.code == 2 and "make no batch" in capsys.readouterr().err
    with pytest.raises(ValueError, match="epochs must be a positive integer"):
        TrainConfig(epochs=0)


def test_train_perception_writes_under_results_by_default(tmp_path, monkeypatch, shipped_weights):
    from objnav_env.pipelines.train_perception import main

    monkeypatch.chdir(tmp_path)
    frames = _frames(tmp_path / "frames", 4)
    main(["--frames", str(frames), "--epochs", "1", "--batch-size", "4", "--threads", "1"])
    assert (tmp_path / "results" / "perception" / "seg_rgbd.pt").is_file()


@pytest.mark.parametrize(
    "module, argv",
    [
        ("fit_stubborn", ["--perception", "noisy"]),
        ("tune_methods", ["--perception", "noisy"]),
        ("train_found", []),
        ("train_perception", []),
        ("calibrate_perception", ["--model", "seg_rgbd"]),
    ],
)
def test_out_and_update_shipped_exclude_each_other(module, argv, capsys):
    import importlib

    main = importlib.import_module(f"objnav_env.pipelines.{module}").main
    with pytest.raises(SystemExit) as done:
        main([*argv, "--out", "somewhere", "--update-shipped"])
    assert done.value.code == 2 and "exclude each other" in capsys.readouterr().err


def test_ppo_card_names_a_missing_history(tmp_path, capsys):
    from objnav_env.agents.ppo.policy import CHECKPOINT_DIR
    from objnav_env.pipelines.ppo_card import main

    shutil.copy(CHECKPOINT_DIR / "ppo_gt.zip", tmp_path / "best.zip")
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--name", "demo", "--history", str(tmp_path / "history.json")])
    assert "--history: no file" in capsys.readouterr().err


def test_build_dataset_needs_an_out_folder(capsys):
    from objnav_env.pipelines.build_dataset import main

    with pytest.raises(SystemExit) as done:
        main([])
    assert done.value.code == 2 and "--out" in capsys.readouterr().err
