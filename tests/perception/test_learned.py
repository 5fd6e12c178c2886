"""Frame sets, training and learned perception at tiny settings (real rendering and torch)."""

import json

import numpy as np
import pytest
import torch

from helpers import render_tiny_frames
from objnav_env.core.categories import CATEGORIES
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.pipeline import MapPipeline, TrackedMethod
from objnav_env.perception.learned import LearnedSegmentation, load_model
from objnav_env.perception.networks import ARCHITECTURES, fold_batch_norms
from objnav_env.pipelines.render_frames import FrameSet
from objnav_env.pipelines.train_perception import (
    TrainConfig,
    _batches,
    class_weights,
    mean_iou,
    train,
)


@pytest.fixture(scope="module")
def tiny_frames(tmp_path_factory):
    folder = tmp_path_factory.mktemp("frames")
    return folder, render_tiny_frames(folder)


def test_frame_set_round_trip_and_content(tiny_frames):
    folder, frames = tiny_frames
    loaded = FrameSet.load(folder / "train.npz")
    assert len(loaded) == len(frames) >= 13
    assert loaded.rgb.shape[1:] == (48, 64, 3) and loaded.rgb.dtype == np.uint8
    assert loaded.depth.dtype == np.uint16 and loaded.semantic.dtype == np.uint8
    assert loaded.depth_metres.max() <= 5.0
    assert len(np.unique(loaded.semantic)) > 3


@pytest.mark.parametrize("augment", [True, False])
def test_training_batches_are_crops_of_the_frames_jittered_only_when_augmenting(
    tiny_frames, augment
):
    _, frames = tiny_frames
    config = TrainConfig(batch_size=4, crop=(32, 24), augment=augment)
    rng = np.random.default_rng(0)
    order = np.random.default_rng(0).permutation(len(frames))
    exact = []
    for start, (rgb, depth, labels) in zip(range(0, len(frames), 4), _batches(frames, config, rng)):
        assert rgb.shape == (4, 3, 24, 32) and depth.shape == (4, 1, 24, 32)
        assert labels.shape == (4, 24, 32)
        index = order[start : start + 4]
        windows = [  # every crop offset of the batch's first frame, unflipped
            frames.semantic[index[0], y : y + 24, x : x + 32]
            for y in range(frames.semantic.shape[1] - 23)
            for x in range(frames.semantic.shape[2] - 31)
        ]
        exact.append(any(np.array_equal(labels[0].numpy(), w) for w in windows))
    # without augmenting every batch is a plain crop; with it, half are flipped (and jittered)
    assert all(exact) if not augment else not all(exact)


def test_frame_set_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.npz.*objnav_env.pipelines.render_frames"):
        FrameSet.load(tmp_path / "missing.npz")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.npz: corrupt"):
        FrameSet.load(tmp_path / "bad.npz")


@pytest.mark.parametrize("architecture", ARCHITECTURES.names())
def test_network_output_shapes(architecture):
    model = ARCHITECTURES.build(architecture, classes=len(CATEGORIES)).eval()
    with torch.no_grad():
        logits = model(torch.rand(2, 3, 120, 160), torch.rand(2, 1, 120, 160) * 5)
    assert logits.shape == (2, len(CATEGORIES), 120, 160) and logits.dtype == torch.float32


@pytest.mark.parametrize("architecture", ["rgb_segnet", "rgbd_segnet"])
def test_folding_batch_norms_keeps_the_outputs(architecture):
    torch.manual_seed(0)
    model = ARCHITECTURES.build(architecture, classes=5)
    for module in model.modules():  # non-trivial running statistics
        if isinstance(module, torch.nn.BatchNorm2d):
            module.running_mean.uniform_(-0.5, 0.5)
            module.running_var.uniform_(0.5, 2.0)
    model.eval()
    rgb, depth = torch.rand(2, 3, 24, 32), torch.rand(2, 1, 24, 32) * 5
    with torch.no_grad():
        expected = model(rgb, depth)
        folded = fold_batch_norms(model)
        assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in folded.modules())
        assert torch.allclose(folded(rgb, depth), expected, atol=1e-4)


@pytest.mark.parametrize("model_name", ["seg_rgb", "seg_rgbd"])
def test_train_smoke_then_load_as_perception(tiny_frames, tmp_path, model_name, monkeypatch):
    folder, frames = tiny_frames
    monkeypatch.chdir(tmp_path)  # checkpoints go to ./runs
    config = TrainConfig(
        model=model_name, widths=(4, 8, 8, 8), epochs=2, batch_size=4, crop=(32, 24)
    )
    record = train(config, folder, tmp_path / "weights")
    assert [e["epoch"] for e in record["epochs"]] == [1, 2]
    assert record["epochs"][-1]["loss"] < record["epochs"][0]["loss"] * 1.05
    assert (
        json.loads((tmp_path / "weights" / f"{model_name}.train.json").read_text())["parameters"]
        > 0
    )
    perception = LearnedSegmentation(model_name, folder=tmp_path / "weights")  # not calibrated yet
    with pytest.raises(
        FileNotFoundError,
        match=f"calibration.json.*calibrate_perception --model {model_name}.*calibrated=False",
    ):
        perception.fitted_temperature()
    uncalibrated = MapPipeline(
        perception, TrackedMethod("averaging", METHODS.build("averaging"), "uncalibrated")
    )
    assert uncalibrated.temperature("uncalibrated") == 1.0  # needs no calibration record
    with pytest.raises(FileNotFoundError, match="calibration.json"):
        MapPipeline(
            perception, TrackedMethod("averaging", METHODS.build("averaging"), "calibrated")
        )
    from objnav_env.core.frame import CameraIntrinsics, CameraPose, Frame

    frame = Frame(
        frames.rgb[0],
        frames.depth_metres[0],
        frames.semantic[0],
        np.zeros((48, 64), np.int32),
        CameraPose((0, 0, 0.88), 0.0, -0.35),
        CameraIntrinsics.from_hfov(64, 48, np.deg2rad(79)),
    )
    a, b = perception(frame), perception(frame)
    assert a.logits.shape == (len(CATEGORIES), 48, 64) and a.logits.dtype == np.float32
    assert a.labels.shape == (48, 64) and a.labels.dtype == np.uint8
    np.testing.assert_array_equal(a.logits, b.logits)  # deterministic
    assert 0.0 <= mean_iou(a.labels[None], frames.semantic[:1], len(CATEGORIES)) <= 1.0

    from objnav_env.pipelines.calibrate_perception import calibrate, format_report

    report = calibrate(model_name, folder, tmp_path / "report.json", weights=tmp_path / "weights")
    for key in (
        "model",
        "temperature",
        "ece_before",
        "ece_after",
        "uece_before",
        "uece_after",
        "pixels",
        "per_class_iou",
    ):
        assert key in json.loads((tmp_path / "report.json").read_text())
    assert (tmp_path / "report.png").stat().st_size > 1000
    assert "per-class IoU" in format_report(report)
    from objnav_env.pipelines.calibrate_perception import write_model_card

    card = write_model_card(report, tmp_path / "weights", folder).read_text()
    assert f"# {model_name}" in card and "ECE" in card and "| chair |" in card
    calibrated = LearnedSegmentation(model_name, folder=tmp_path / "weights")
    assert calibrated.fitted_temperature() == pytest.approx(report["temperature"], abs=1e-3)
    pipeline = MapPipeline(
        calibrated, TrackedMethod("averaging", METHODS.build("averaging"), "calibrated")
    )
    assert pipeline.temperature("calibrated") == calibrated.fitted_temperature()
    assert pipeline.temperature("uncalibrated") == 1.0

    if model_name == "seg_rgb":
        from objnav_env.perception.detector import DetectorConfig, InstanceDetector

        detector = InstanceDetector(
            config=DetectorConfig(score_threshold=0.0, min_area=0.0), folder=tmp_path / "weights"
        )
        output = detector(frame)
        assert not detector.provides_probabilities and output.logits is None
        assert output.detections, "a zero threshold keeps every predicted furniture region"
        for detection in output.detections:
            assert detection.mask.shape == (48, 64) and detection.mask.dtype == bool
            assert 0.0 <= detection.score <= 1.0
            assert (output.labels[detection.mask] == detection.category).all()
        covered = np.logical_or.reduce([d.mask for d in output.detections])
        assert (output.labels[~covered] == 0).all()  # no per-pixel labels outside instances


def test_missing_and_corrupt_weights_say_how_to_regenerate(tmp_path):
    with pytest.raises(
        FileNotFoundError,
        match="seg_rgbd.pt.*objnav_env.pipelines.train_perception --model seg_rgbd",
    ):
        load_model("seg_rgbd", tmp_path)
    (tmp_path / "seg_rgbd.pt").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="cannot load weights"):
        load_model("seg_rgbd", tmp_path)


@pytest.mark.parametrize(
    "method", ["stubborn", "latest_filtered", "log_odds", "averaging", "weighted_averaging"]
)
def test_env_refuses_probability_method_for_label_only_perception(method):
    import gymnasium as gym

    for perception in ("gt", "detector"):
        with pytest.raises(ValueError, match=f"needs class probabilities.*'{perception}'"):
            gym.make("objnav_env:ObjNav-v0", perception=perception, method=method)
    gym.make("objnav_env:ObjNav-v0", perception="seg_rgb", method=method).close()


def test_inference_runs_on_its_own_thread_count_and_restores_the_processs():
    import torch

    from objnav_env.perception.learned import LearnedSegmentation

    seen = []
    model = LearnedSegmentation("seg_rgbd")  # default: 1 thread, safe in any env worker
    model.model.register_forward_pre_hook(
        lambda module, inputs: seen.append(torch.get_num_threads())
    )
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        rgb, depth = np.zeros((1, 120, 160, 3), np.uint8), np.ones((1, 120, 160), np.float32)
        model.logits(rgb, depth)
        model.threads = 2
        model.logits(rgb, depth)
        assert seen == [1, 2] and torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
    with pytest.raises(ValueError, match="threads must be a positive integer"):
        LearnedSegmentation("seg_rgbd", threads=0)


def test_every_torch_op_of_inference_runs_on_the_models_threads_with_onednn(monkeypatch):
    """The input conversion too (an op left on the process's pool leaves its OpenMP threads
    spinning and slowed two env workers 4x), and oneDNN on even where the caller turned it off
    (PPO rollouts do): the logits are the same bits either way."""
    import torch

    from objnav_env.perception import learned

    seen = []
    real = learned.to_tensors

    def recording(rgb, depth):
        seen.append((torch.get_num_threads(), torch.backends.mkldnn.enabled))
        return real(rgb, depth)

    monkeypatch.setattr(learned, "to_tensors", recording)
    model = LearnedSegmentation("seg_rgbd")
    rgb = np.random.default_rng(0).integers(0, 255, (1, 120, 160, 3), dtype=np.uint8)
    depth = np.full((1, 120, 160), 2.0, np.float32)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        reference = model.logits(rgb, depth)
        torch.backends.mkldnn.enabled = False
        without = model.logits(rgb, depth)
        assert not torch.backends.mkldnn.enabled
    finally:
        torch.set_num_threads(before)
        torch.backends.mkldnn.enabled = True
    assert seen == [(1, True), (1, True)]
    np.testing.assert_array_equal(without, reference)


def test_the_env_option_sets_the_models_threads():
    import gymnasium as gym

    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception="seg_rgbd",
        method="weighted_averaging",
        torch_threads=2,
    )
    assert env.unwrapped.perception.threads == 2
    env.close()
    assert (
        gym.make(
            "objnav_env:ObjNav-v0", split="val", perception="detector", method="hits_views"
        ).unwrapped.perception.segmentation.threads
        == 1
    )


def test_median_frequency_weights_balance_by_the_frames_that_show_a_class():
    """Class 1 covers 6 of the 8 pixels of the frames that show it, class 2 covers 2 of 4:
    the median frequency 0.625 over each; void and the unseen class 3 keep weight 1."""
    semantic = np.array([[[1, 1], [1, 1]], [[1, 1], [2, 2]]], np.uint8)
    weights = class_weights(semantic, 4, "median_frequency")
    np.testing.assert_allclose(weights.numpy(), [1.0, 0.625 / 0.75, 0.625 / 0.5, 1.0], rtol=1e-6)
    square_root = class_weights(semantic, 4, "inverse_sqrt").numpy()
    assert square_root[2] > square_root[1] and square_root.min() >= 0.2


def test_class_weighting_reads_older_records_and_refuses_unknown_names():
    assert TrainConfig(class_weighting=True).class_weighting == "inverse_sqrt"
    assert TrainConfig(class_weighting=False).class_weighting == "none"
    with pytest.raises(ValueError, match="median_frequency"):
        TrainConfig(class_weighting="median")
