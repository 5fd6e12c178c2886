from __future__ import annotations

import json
import math

import numpy as np
import pytest

from objnav_env.perception.calibration import (
    Calibration,
    ece,
    expected_calibration_error,
    fit_temperature,
    negative_log_likelihood,
    normalized_entropy,
    per_class_iou,
    plot_reliability,
    precision_recall,
    reliability_bins,
    softmax,
    uece,
)


def sample_labels(probabilities: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One class per row of (N, C) probabilities (inverse-CDF, vectorised)."""
    cdf = np.cumsum(probabilities, axis=1)
    return np.minimum((rng.random((len(cdf), 1)) > cdf).sum(axis=1), probabilities.shape[1] - 1)


def synthetic(temperature: float, n: int = 60_000, classes: int = 10, seed: int = 0):
    rng = np.random.default_rng(seed)
    logits = rng.normal(0.0, 3.0, size=(n, classes))
    return logits, sample_labels(softmax(logits, temperature, axis=1), rng)


def test_softmax_and_entropy():
    z = np.array([[1.0, 2.0], [3.0, 2.0], [0.0, 0.0]], dtype=np.float32)
    p = softmax(z, axis=1)
    assert p.dtype == np.float32
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(softmax(z, 2.0, axis=1), softmax(z / 2.0, axis=1), rtol=1e-6)
    np.testing.assert_allclose(softmax(z.T, axis=0), p.T)
    np.testing.assert_allclose(normalized_entropy(np.full((4, 3), 0.25)), 1.0)
    np.testing.assert_allclose(normalized_entropy(np.eye(5), axis=1), 0.0, atol=1e-9)
    with pytest.raises(ValueError, match="temperature"):
        softmax(z, 0.0)


def test_ece_of_calibrated_predictions_is_near_zero():
    logits, labels = synthetic(1.0, n=200_000)
    assert ece(logits, labels) < 0.01
    assert uece(logits, labels) < 0.2  # entropy is not max-probability: only a sanity bound


def test_ece_hand_computed():
    correct = np.arange(1000) < 600
    assert expected_calibration_error(np.full(1000, 0.9), correct) == pytest.approx(0.3)
    # Two bins: 0.25 with 50% right (gap 0.25) and 0.95 all right (gap 0.05), equal weights.
    confidence = np.array([0.25, 0.25, 0.95, 0.95])
    hits = np.array([True, False, True, True])
    assert expected_calibration_error(confidence, hits) == pytest.approx(0.15)


def test_reliability_bins():
    bins = reliability_bins(np.array([0.0, 0.05, 0.55, 1.0]), np.array([1, 0, 1, 1], bool), bins=10)
    np.testing.assert_allclose(bins.edges, np.linspace(0, 1, 11))
    np.testing.assert_array_equal(bins.counts, [2, 0, 0, 0, 0, 1, 0, 0, 0, 1])
    assert bins.accuracy[0] == 0.5 and bins.confidence[0] == pytest.approx(0.025)
    assert np.isnan(bins.accuracy[1]) and np.isnan(bins.confidence[1])
    with pytest.raises(ValueError, match="confidence"):
        reliability_bins(np.array([1.2]), np.array([True]))


def test_uece_sanity():
    rng = np.random.default_rng(1)
    classes = 4
    labels = rng.integers(classes, size=10_000)
    sharp = np.eye(classes)[labels] * 40.0
    assert uece(sharp, labels) == pytest.approx(0.0, abs=1e-6)
    flat = np.zeros((10_000, classes))  # confidence 1 - u = 0; argmax is class 0
    assert uece(flat, labels) == pytest.approx(np.mean(labels == 0), abs=1e-9)
    logits, labels = synthetic(1.0, n=20_000)
    assert 0.0 <= uece(logits, labels) <= 1.0
    assert uece(logits, labels, temperature=0.5) != uece(logits, labels)


@pytest.mark.parametrize("t_true", [2.5, 0.6])
def test_fit_temperature_recovers_truth(t_true):
    logits, labels = synthetic(t_true)
    t = fit_temperature(logits, labels)
    assert t == pytest.approx(t_true, rel=0.05)
    assert ece(logits, labels, temperature=t) < ece(logits, labels)
    assert negative_log_likelihood(logits, labels, t) < negative_log_likelihood(logits, labels)


def test_fit_temperature_subsample_is_deterministic():
    logits, labels = synthetic(2.0, n=30_000)
    a = fit_temperature(logits, labels, max_samples=10_000)
    assert a == fit_temperature(logits, labels, max_samples=10_000)
    assert a == pytest.approx(2.0, rel=0.1)
    with pytest.raises(ValueError, match="bounds"):
        fit_temperature(logits, labels, bounds=(2.0, 1.0))
    with pytest.raises(ValueError, match="labels"):
        fit_temperature(logits, labels + 10)


def test_plot_reliability_writes_png(tmp_path):
    logits, labels = synthetic(2.5, n=5_000)
    confidence = softmax(logits, axis=1).max(axis=1)
    before = reliability_bins(confidence, logits.argmax(1) == labels)
    after = reliability_bins(softmax(logits, 2.5, axis=1).max(axis=1), logits.argmax(1) == labels)
    path = tmp_path / "plots" / "reliability.png"
    plot_reliability(before, after, "synthetic", path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_calibration_json_round_trip(tmp_path):
    record = Calibration("unet", 1.7, 0.12, 0.02, 0.2, 0.05, np.int64(12345))
    path = tmp_path / "weights" / "unet.calibration.json"
    record.to_json(path)
    assert Calibration.from_json(path) == record
    assert isinstance(json.loads(path.read_text())["pixels"], int)


def test_calibration_json_errors(tmp_path):
    missing = tmp_path / "missing.json"
    with pytest.raises(
        FileNotFoundError, match="missing.json.*objnav_env.pipelines.calibrate_perception --model"
    ):
        Calibration.from_json(missing)
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{not json")
    with pytest.raises(ValueError, match="corrupt.json.*calibrate_perception --model NAME"):
        Calibration.from_json(corrupt)
    good = {
        "model": "unet",
        "temperature": 1.5,
        "ece_before": 0.1,
        "ece_after": 0.05,
        "uece_before": 0.2,
        "uece_after": 0.1,
        "pixels": 10,
    }
    for broken in (
        {**good, "temperature": math.nan},
        {**good, "ece_after": 2.0},
        {"model": "unet"},
        [1, 2],
    ):
        path = tmp_path / "broken.json"
        path.write_text(json.dumps(broken))
        with pytest.raises(ValueError, match="broken.json"):
            Calibration.from_json(path)
    with pytest.raises(ValueError, match="temperature"):
        Calibration("unet", -1.0, 0.1, 0.1, 0.1, 0.1, 1)


def test_per_class_iou_hand_checked():
    target = np.array([[0, 1, 1], [2, 2, 0]])
    predicted = np.array([[1, 1, 2], [2, 0, 0]])
    iou = per_class_iou(predicted, target, num_classes=4)
    # Scored pixels (target != 0): t=1->p=1, t=1->p=2, t=2->p=2, t=2->p=0.
    # class 1: I=1, U=2 (target) + 1 (pred) - 1 = 2; class 2: I=1, U=2 + 2 - 1 = 3.
    assert np.isnan(iou[0]) and np.isnan(iou[3])
    assert iou[1] == pytest.approx(0.5) and iou[2] == pytest.approx(1 / 3)
    all_pixels = per_class_iou(predicted, target, num_classes=4, ignore_index=None)
    assert all_pixels[0] == pytest.approx(1 / 3)  # I = 1, U = 2 + 2 - 1
    with pytest.raises(ValueError, match="predicted"):
        per_class_iou(predicted + 5, target, num_classes=4)


def test_precision_recall():
    target = np.array([3, 3, 3, 1, 1])
    predicted = np.array([3, 3, 1, 3, 1])
    assert precision_recall(predicted, target, 3) == pytest.approx((2 / 3, 2 / 3))
    precision, recall = precision_recall(predicted, target, 7)
    assert math.isnan(precision) and math.isnan(recall)
