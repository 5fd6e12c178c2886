"""Calibration math: softmax, uncertainty, ECE / uECE, temperature scaling, IoU.

Conventions: logits are (N, C) with ``labels`` (N,) the true class index in [0, C) (the
caller drops pixels it does not score, e.g. invalid depth). ECE uses 10 equal-width
confidence bins, weighted by counts (Guo et al. 2017); uECE is the same with
confidence = 1 - normalised entropy.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

#: Rows processed at a time by the (N, C) functions, so millions of pixels fit in memory.
CHUNK_ROWS = 1 << 18

REGENERATE = "python -m objnav_env.pipelines.calibrate_perception --model {model} --update-shipped"


def softmax(logits: np.ndarray, temperature: float = 1.0, axis: int = 0) -> np.ndarray:
    """Probabilities of ``logits / temperature`` along ``axis``, computed in the input's
    floating precision (float32 stays float32, float64 stays float64)."""
    _check_temperature(temperature)
    logits = np.asarray(logits)
    # In the input's precision (float32 per map update; callers cast to float64 for fitting).
    z = logits.astype(np.result_type(logits.dtype, np.float32), copy=False) / temperature
    z -= z.max(axis=axis, keepdims=True)
    p = np.exp(z)
    p /= p.sum(axis=axis, keepdims=True)
    return p


def normalized_entropy(probabilities: np.ndarray, axis: int = 0) -> np.ndarray:
    """H(p) / log C along ``axis``, in [0, 1] (0 = one-hot, 1 = uniform); C = that axis' size.

    Computed in the input's precision (float32 stays float32: this runs per map update).
    """
    p = np.asarray(probabilities)
    if p.dtype not in (np.float32, np.float64):
        p = p.astype(np.float64)
    classes = p.shape[axis]
    log_p = np.maximum(p, 1e-12)
    np.log(log_p, out=log_p)
    if p.ndim == 2 and axis in (1, -1):
        entropy = -np.einsum("ij,ij->i", p, log_p)
    else:
        entropy = -(p * log_p).sum(axis=axis)
    if classes < 2:
        return np.zeros_like(entropy)
    entropy /= np.log(classes)
    return np.clip(entropy, 0.0, 1.0, out=entropy)


@dataclass(frozen=True)
class ReliabilityBins:
    """Equal-width confidence bins: what a reliability diagram needs.

    Attributes:
        edges: (B + 1,) bin edges from 0 to 1.
        confidence: (B,) mean confidence per bin (NaN where empty).
        accuracy: (B,) share of correct predictions per bin (NaN where empty).
        counts: (B,) int64 predictions per bin.
    """

    edges: np.ndarray
    confidence: np.ndarray
    accuracy: np.ndarray
    counts: np.ndarray

    @property
    def ece(self) -> float:
        """Count-weighted mean |accuracy - confidence| over non-empty bins, in [0, 1]."""
        seen = self.counts > 0
        weights = self.counts[seen] / self.counts.sum()
        return float(np.sum(weights * np.abs(self.accuracy[seen] - self.confidence[seen])))


def reliability_bins(
    confidence: np.ndarray, correct: np.ndarray, bins: int = 10
) -> ReliabilityBins:
    """Bin predictions by confidence (bin b holds [b/B, (b+1)/B), the last one includes 1).

    Args:
        confidence: (N,) confidence in [0, 1].
        correct: (N,) bool, whether each prediction is right.
        bins: number of equal-width bins B.
    """
    confidence = np.asarray(confidence, dtype=np.float64).ravel()
    correct = np.asarray(correct).ravel()
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
        raise ValueError(f"bins must be a positive int, got {bins!r}")
    if confidence.shape != correct.shape or confidence.size == 0:
        raise ValueError(
            f"need as many confidences as correct flags (> 0), got {confidence.size}, {correct.size}"
        )
    if not np.all((confidence >= 0.0) & (confidence <= 1.0)):
        raise ValueError("confidence must lie in [0, 1] (NaN is not allowed)")
    index = np.minimum((confidence * bins).astype(np.int64), bins - 1)
    counts = np.bincount(index, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_confidence = np.bincount(index, weights=confidence, minlength=bins) / counts
        accuracy = np.bincount(index, weights=correct.astype(np.float64), minlength=bins) / counts
    return ReliabilityBins(np.linspace(0.0, 1.0, bins + 1), mean_confidence, accuracy, counts)


def expected_calibration_error(
    confidence: np.ndarray, correct: np.ndarray, bins: int = 10
) -> float:
    """ECE of (N,) confidences in [0, 1] against (N,) bool correctness, in [0, 1]."""
    return reliability_bins(confidence, correct, bins).ece


def _checked(logits: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    logits, labels = np.asarray(logits), np.asarray(labels)
    if logits.ndim != 2 or labels.shape != (logits.shape[0],) or logits.shape[0] == 0:
        raise ValueError(
            f"need logits (N, C) and labels (N,) with N > 0, got {logits.shape}, {labels.shape}"
        )
    if (
        not np.issubdtype(labels.dtype, np.integer)
        or labels.min() < 0
        or labels.max() >= logits.shape[1]
    ):
        raise ValueError(f"labels must be integer class indices in [0, {logits.shape[1]})")
    return logits, labels


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _check_temperature(temperature: float) -> None:
    if not (_is_number(temperature) and np.isfinite(temperature) and temperature > 0):
        raise ValueError(f"temperature must be a finite number > 0, got {temperature!r}")


def _confidences(
    logits: np.ndarray, labels: np.ndarray, temperature: float, kind: str
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) confidence ("max" probability or "entropy" 1 - u) and (N,) correctness, chunked."""
    logits, labels = _checked(logits, labels)
    _check_temperature(temperature)
    confidence = np.empty(len(labels))
    correct = np.empty(len(labels), dtype=bool)
    for start in range(0, len(labels), CHUNK_ROWS):
        rows = slice(start, start + CHUNK_ROWS)
        p = softmax(logits[rows].astype(np.float64), temperature, axis=1)
        confidence[rows] = p.max(axis=1) if kind == "max" else 1.0 - normalized_entropy(p, axis=1)
        correct[rows] = p.argmax(axis=1) == labels[rows]
    return confidence, correct


def ece(logits: np.ndarray, labels: np.ndarray, temperature: float = 1.0, bins: int = 10) -> float:
    """ECE of softmax(logits / T), confidence = max probability. logits (N, C), labels (N,)."""
    return expected_calibration_error(*_confidences(logits, labels, temperature, "max"), bins)


def uece(logits: np.ndarray, labels: np.ndarray, temperature: float = 1.0, bins: int = 10) -> float:
    """Uncertainty ECE: confidence = 1 - normalised entropy of softmax(logits / T)."""
    return expected_calibration_error(*_confidences(logits, labels, temperature, "entropy"), bins)


def negative_log_likelihood(
    logits: np.ndarray, labels: np.ndarray, temperature: float = 1.0
) -> float:
    """Mean NLL (nats) of the labels under softmax(logits / T); logits (N, C), labels (N,)."""
    logits, labels = _checked(logits, labels)
    _check_temperature(temperature)
    total = 0.0
    for start in range(0, len(labels), CHUNK_ROWS):
        z = logits[start : start + CHUNK_ROWS].astype(np.float64) / temperature
        top = z.max(axis=1)
        log_norm = top + np.log(np.exp(z - top[:, None]).sum(axis=1))
        total += float(np.sum(log_norm - z[np.arange(len(z)), labels[start : start + CHUNK_ROWS]]))
    return total / len(labels)


def fit_temperature(
    logits: np.ndarray,
    labels: np.ndarray,
    bounds: tuple[float, float] = (0.05, 20.0),
    max_samples: int = 1_000_000,
) -> float:
    """Temperature T minimising the NLL of softmax(logits / T) (Guo et al. 2017).

    Bounded 1-D search over log T. Above ``max_samples`` rows an evenly strided
    (deterministic) subsample is used.

    Args:
        logits: (N, C) logits.
        labels: (N,) true class indices.
        bounds: (low, high) search interval for T, 0 < low < high.
        max_samples: most rows used in the fit.
    """
    logits, labels = _checked(logits, labels)
    low, high = bounds
    if not (np.isfinite(high) and 0 < low < high):
        raise ValueError(f"bounds must be (low, high) with 0 < low < high, got {bounds!r}")
    if max_samples < 1:
        raise ValueError(f"max_samples must be >= 1, got {max_samples!r}")
    if len(labels) > max_samples:
        rows = np.linspace(0, len(labels) - 1, max_samples).astype(np.int64)
        logits, labels = logits[rows], labels[rows]
    logits = logits.astype(np.float64)
    result = minimize_scalar(
        lambda log_t: negative_log_likelihood(logits, labels, math.exp(log_t)),
        bounds=(math.log(low), math.log(high)),
        method="bounded",
        options={"xatol": 1e-5},
    )
    return float(math.exp(result.x))


def plot_reliability(
    bins_before: ReliabilityBins, bins_after: ReliabilityBins, title: str, path: str | Path
) -> None:
    """Write a PNG reliability diagram: accuracy per confidence bin, before vs after calibration.

    Each bin's gap to the diagonal is drawn in one of two ways: confidence above accuracy
    (overconfident) as a red bar above the accuracy bar, accuracy above confidence
    (underconfident) as the hatched top of the accuracy bar.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 4.8), layout="constrained")
    FigureCanvasAgg(figure)
    for axes, bins, name in zip(
        figure.subplots(1, 2, sharey=True), (bins_before, bins_after), ("before", "after")
    ):
        centres = (bins.edges[:-1] + bins.edges[1:]) / 2
        width = np.diff(bins.edges)
        accuracy = np.nan_to_num(bins.accuracy)
        gap = np.nan_to_num(bins.confidence - bins.accuracy)
        axes.bar(
            centres,
            accuracy,
            width=width,
            edgecolor="black",
            color="tab:blue",
            label="accuracy per confidence bin",
        )
        over, under = np.maximum(gap, 0.0), np.maximum(-gap, 0.0)
        axes.bar(
            centres,
            over,
            bottom=accuracy,
            width=width,
            color="tab:red",
            alpha=0.35,
            label="gap: confidence above accuracy (overconfident)",
        )
        axes.bar(
            centres,
            under,
            bottom=accuracy - under,
            width=width,
            color="tab:blue",
            edgecolor="white",
            hatch="///",
            linewidth=0,
            label="gap: accuracy above confidence (underconfident)",
        )
        axes.plot([0, 1], [0, 1], "k--", linewidth=1, label="perfect calibration")
        axes.set(
            xlim=(0, 1),
            ylim=(0, 1),
            xlabel="confidence (the predicted class's probability)",
            title=f"{name} calibration: ECE {bins.ece:.3f}",
        )
    figure.axes[0].set_ylabel("accuracy (share of pixels correct)")
    figure.legend(
        *figure.axes[0].get_legend_handles_labels(),
        loc="outside lower center",
        ncol=2,
        fontsize=9,
        frameon=False,
    )
    figure.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, format="png", dpi=100)


@dataclass(frozen=True)
class Calibration:
    """Temperature and calibration errors of one perception model (stored next to its weights).

    Attributes:
        model: perception model name.
        temperature: fitted temperature T > 0.
        ece_before, ece_after: ECE at T = 1 and at the fitted T, in [0, 1].
        uece_before, uece_after: uECE at T = 1 and at the fitted T, in [0, 1].
        pixels: number of labelled pixels the fit used.
    """

    model: str
    temperature: float
    ece_before: float
    ece_after: float
    uece_before: float
    uece_after: float
    pixels: int

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or not self.model:
            raise ValueError(f"Calibration.model must be a non-empty string, got {self.model!r}")
        _check_temperature(self.temperature)
        object.__setattr__(self, "temperature", float(self.temperature))
        for name in ("ece_before", "ece_after", "uece_before", "uece_after"):
            value = getattr(self, name)
            if not (_is_number(value) and 0.0 <= value <= 1.0):
                raise ValueError(f"Calibration.{name} must be a number in [0, 1], got {value!r}")
            object.__setattr__(self, name, float(value))
        if not (
            isinstance(self.pixels, (int, np.integer))
            and not isinstance(self.pixels, bool)
            and self.pixels >= 0
        ):
            raise ValueError(f"Calibration.pixels must be an int >= 0, got {self.pixels!r}")
        object.__setattr__(self, "pixels", int(self.pixels))

    def to_json(self, path: str | Path) -> None:
        """Write the record as JSON (parent folders are created)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def from_json(cls, path: str | Path) -> Calibration:
        """Read a record written by :meth:`to_json`.

        Raises:
            FileNotFoundError: if the file is missing.
            ValueError: if it is not valid JSON, lacks or adds fields, or holds NaN / out-of-range values.
        """
        path = Path(path)
        # A shipped file is named <model>.calibration.json; its "model" field says so too.
        model = (
            path.name.removesuffix(".calibration.json")
            if path.name.endswith(".calibration.json")
            else "NAME"
        )
        hint = f"regenerate it with `{REGENERATE.format(model=model)}`"
        if not path.is_file():
            raise FileNotFoundError(f"calibration file {path} not found; {hint}")
        try:
            data = json.loads(path.read_text())
            if not isinstance(data, dict):
                raise ValueError(f"expected a JSON object, got {type(data).__name__}")
            hint = f"regenerate it with `{REGENERATE.format(model=data.get('model') or model)}`"
            names = {field.name for field in fields(cls)}
            if set(data) != names:
                raise ValueError(f"fields {sorted(data)} differ from {sorted(names)}")
            return cls(**data)
        except (ValueError, TypeError, UnicodeDecodeError) as error:
            raise ValueError(f"calibration file {path} is corrupt ({error}); {hint}") from None


def per_class_iou(
    predicted: np.ndarray, target: np.ndarray, num_classes: int, ignore_index: int | None = 0
) -> np.ndarray:
    """(num_classes,) intersection over union per class; NaN for classes absent from both.

    Pixels whose target is ``ignore_index`` are not scored (and that class is NaN).
    """
    predicted = np.asarray(predicted).ravel().astype(np.int64)
    target = np.asarray(target).ravel().astype(np.int64)
    if predicted.shape != target.shape:
        raise ValueError(
            f"predicted and target must have the same size, got {predicted.size}, {target.size}"
        )
    for name, values in (("predicted", predicted), ("target", target)):
        if values.size and (values.min() < 0 or values.max() >= num_classes):
            raise ValueError(f"{name} labels must lie in [0, {num_classes})")
    if ignore_index is not None:
        keep = target != ignore_index
        predicted, target = predicted[keep], target[keep]
    matrix = np.bincount(target * num_classes + predicted, minlength=num_classes**2).reshape(
        num_classes, num_classes
    )
    intersection = np.diag(matrix).astype(np.float64)
    union = matrix.sum(axis=0) + matrix.sum(axis=1) - intersection
    iou = np.full(num_classes, np.nan)
    np.divide(intersection, union, out=iou, where=union > 0)
    if ignore_index is not None and 0 <= ignore_index < num_classes:
        iou[ignore_index] = np.nan
    return iou


def precision_recall(
    predicted: np.ndarray, target: np.ndarray, category: int
) -> tuple[float, float]:
    """Pixel precision and recall of one category (NaN where never predicted / never present)."""
    predicted, target = np.asarray(predicted), np.asarray(target)
    if predicted.shape != target.shape:
        raise ValueError(
            f"predicted and target must have the same shape, got {predicted.shape}, {target.shape}"
        )
    hit_predicted, hit_target = predicted == category, target == category
    true_positive = float(np.sum(hit_predicted & hit_target))
    predicted_count, target_count = float(hit_predicted.sum()), float(hit_target.sum())
    precision = true_positive / predicted_count if predicted_count else math.nan
    recall = true_positive / target_count if target_count else math.nan
    return precision, recall
