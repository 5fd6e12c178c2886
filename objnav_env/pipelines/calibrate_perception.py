"""Fit a model's temperature and report its calibration and segmentation quality.

Example:
    python -m objnav_env.pipelines.calibrate_perception --model seg_rgbd --report results/calibration_seg_rgbd.json

The temperature is fitted (NLL) on the calibration frames (apartments no policy uses);
ECE / uECE before and after scaling, per-class IoU and target precision / recall are
measured on the test frames (val scenes). Writes the report JSON with a reliability diagram
PNG beside it (the paper's Fig. 3), and the temperature (``<model>.calibration.json``) and the
model card (``<model>.md``) to ``--out`` (default: the report's folder). ``--update-shipped``
writes those two beside the weights instead (``--weights``, the shipped ``weights/`` by
default), which is how the shipped files are made:

    python -m objnav_env.pipelines.calibrate_perception --model seg_rgbd --update-shipped
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES, category_index
from objnav_env.perception.calibration import (
    Calibration,
    ece,
    fit_temperature,
    per_class_iou,
    plot_reliability,
    precision_recall,
    reliability_bins,
    softmax,
    uece,
)
from objnav_env.perception.learned import WEIGHTS_DIR, LearnedSegmentation
from objnav_env.perception.networks import MODELS
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.render_frames import FrameSet
from objnav_env.pipelines.train_perception import class_weighting_name

#: Labelled pixels sampled per frame for the calibration statistics.
PIXELS_PER_FRAME = 1500


def sampled_logits(
    model: LearnedSegmentation, frames: FrameSet, rng: np.random.Generator, batch: int = 16
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Logits (N, C) and env-category labels (N,) at sampled valid-depth pixels, plus the
    full-frame argmax predictions (F, H, W) for IoU."""
    logits, labels, predictions = [], [], []
    for start in range(0, len(frames), batch):
        rgb = frames.rgb[start : start + batch]
        depth = frames.depth_metres[start : start + batch]
        output = model.logits(rgb, depth)  # (B, C, H, W)
        predictions.append(model.class_to_category[output.argmax(axis=1)].astype(np.uint8))
        for index in range(len(rgb)):
            valid = np.flatnonzero(depth[index].ravel() > 0)
            if len(valid) == 0:
                continue
            chosen = rng.choice(valid, size=min(PIXELS_PER_FRAME, len(valid)), replace=False)
            logits.append(output[index].reshape(output.shape[1], -1)[:, chosen].T)
            labels.append(frames.semantic[start + index].ravel()[chosen])
    # Model classes are env categories in shipped models; map labels to class indices.
    to_class = np.full(256, -1, dtype=np.int64)
    to_class[model.class_to_category] = np.arange(len(model.class_to_category))
    class_labels = to_class[np.concatenate(labels)]
    return np.concatenate(logits).astype(np.float32), class_labels, np.concatenate(predictions)


def calibrate(
    model_name: str,
    frames_dir: Path,
    report_path: Path,
    weights: Path = WEIGHTS_DIR,
    seed: int = 0,
    out: Path | None = None,
) -> dict:
    """Fit, measure and write everything; returns the report.

    Args:
        model_name: the model to calibrate, read from ``weights``.
        frames_dir: folder with ``calib.npz`` and ``test.npz`` (``render_frames``).
        report_path: the report JSON; the reliability diagram goes beside it.
        weights: folder of the model's weights.
        seed: seed of the pixel sampling.
        out: folder of ``<model>.calibration.json`` (default: ``weights``).
    """
    model = LearnedSegmentation(model_name, folder=weights)  # raw logits: the fit needs no record
    rng = np.random.default_rng(seed)
    calib_logits, calib_labels, _ = sampled_logits(
        model, FrameSet.load(frames_dir / "calib.npz"), rng
    )
    temperature = fit_temperature(calib_logits, calib_labels)
    test = FrameSet.load(frames_dir / "test.npz")
    test_logits, test_labels, predictions = sampled_logits(model, test, rng)
    calibration = Calibration(
        model=model_name,
        temperature=float(temperature),
        ece_before=ece(test_logits, test_labels),
        ece_after=ece(test_logits, test_labels, temperature),
        uece_before=uece(test_logits, test_labels),
        uece_after=uece(test_logits, test_labels, temperature),
        pixels=int(len(calib_labels)),
    )
    (out or weights).mkdir(parents=True, exist_ok=True)
    calibration.to_json((out or weights) / f"{model_name}.calibration.json")
    valid = test.depth > 0
    iou = per_class_iou(
        np.where(valid, predictions, 0), np.where(valid, test.semantic, 0), len(CATEGORIES)
    )
    targets = {}
    for name in TARGET_CATEGORIES:
        precision, recall = precision_recall(
            predictions[valid], test.semantic[valid], category_index(name)
        )
        targets[name] = {"precision": _round(precision), "recall": _round(recall)}
    report = {
        "model": model_name,
        "temperature": round(calibration.temperature, 4),
        "ece_before": round(calibration.ece_before, 4),
        "ece_after": round(calibration.ece_after, 4),
        "uece_before": round(calibration.uece_before, 4),
        "uece_after": round(calibration.uece_after, 4),
        "pixels": calibration.pixels,
        "test_pixels": int(len(test_labels)),
        "per_class_iou": {c: _round(v) for c, v in zip(CATEGORIES, iou) if c != "void"},
        "mean_iou": _round(float(np.nanmean(iou[1:]))),
        "targets": targets,
    }
    report.update(error_profile(test, predictions, test_logits, test_labels, temperature))
    report_path.parent.mkdir(parents=True, exist_ok=True)
    report_path.write_text(json.dumps(report, indent=1))
    _diagram(test_logits, test_labels, temperature, model_name, report_path.with_suffix(".png"))
    return report


#: Depth bins (metres) of the recall-by-distance profile.
DEPTH_BINS = (0.5, 2.0, 3.5, 5.0)


def error_profile(
    frames: FrameSet,
    predictions: np.ndarray,
    logits: np.ndarray,
    labels: np.ndarray,
    temperature: float,
) -> dict:
    """The kinds of errors the paper describes, measured on the test frames.

    - ``target_recall_by_depth``: share of target-category pixels predicted as their
      category, per depth bin (misses at distance);
    - ``target_precision_by_depth``: share of pixels predicted as some target category that
      are that category, per depth bin (false detections at distance);
    - ``false_target_pixels``: share of non-target pixels predicted as some target
      (false detections);
    - ``overconfident_errors``: share of wrong sampled pixels with max probability > 0.9,
      before and after temperature scaling.
    """
    targets = np.array([category_index(c) for c in TARGET_CATEGORIES])
    depth = frames.depth_metres
    truth = frames.semantic
    is_target = np.isin(truth, targets) & (depth > 0)
    predicted_target = np.isin(predictions, targets) & (depth > 0)
    recall, precision = {}, {}
    for low, high in zip(DEPTH_BINS[:-1], DEPTH_BINS[1:]):
        in_depth = (depth >= low) & (depth < high)
        in_bin = is_target & in_depth
        recall[f"{low}-{high} m"] = _round(
            float((predictions[in_bin] == truth[in_bin]).mean()) if in_bin.any() else float("nan")
        )
        claimed = predicted_target & in_depth
        precision[f"{low}-{high} m"] = _round(
            float((predictions[claimed] == truth[claimed]).mean())
            if claimed.any()
            else float("nan")
        )
    others = (~np.isin(truth, targets)) & (depth > 0)
    overconfident = {}
    for key, t in (("before", 1.0), ("after", temperature)):
        p = softmax(logits.astype(np.float64), t, axis=1)
        wrong = p.argmax(axis=1) != labels
        overconfident[key] = _round(
            float((p.max(axis=1)[wrong] > 0.9).mean()) if wrong.any() else 0.0
        )
    return {
        "target_recall_by_depth": recall,
        "target_precision_by_depth": precision,
        "false_target_pixels": _round(float(np.isin(predictions[others], targets).mean())),
        "overconfident_errors": overconfident,
    }


def _diagram(
    logits: np.ndarray, labels: np.ndarray, temperature: float, name: str, path: Path
) -> None:
    bins = []
    for t in (1.0, temperature):
        p = softmax(logits.astype(np.float64), t, axis=1)
        bins.append(reliability_bins(p.max(axis=1), p.argmax(axis=1) == labels))
    title = f"{name}: before and after temperature scaling (T = {temperature:.2f})"
    plot_reliability(bins[0], bins[1], title, path)


#: The ``train_perception`` flag of each class weighting (the default needs none).
_WEIGHTING_FLAGS = {
    "inverse_sqrt": "",
    "none": " --no-class-weights",
    "median_frequency": " --class-weighting median_frequency",
}


def write_model_card(
    report: dict,
    weights: Path = WEIGHTS_DIR,
    frames_dir: Path = Path("data/frames"),
    out: Path | None = None,
) -> Path:
    """Write ``<model>.md`` to ``out`` (default: ``weights``) from the training record in
    ``weights`` and the calibration report; returns its path."""
    name = report["model"]
    record = json.loads((weights / f"{name}.train.json").read_text())
    config = record["config"]
    summary_path = frames_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    frames = summary.get("sets", {})
    sets = (
        ", ".join(f"{v['frames']} {k}" for k, v in frames.items()) or "see data/frames/summary.json"
    )
    shift = summary.get("shift", {"strength": 0.0, "seed": 0})
    render_command = summary.get(
        "command",
        f"python -m objnav_env.pipelines.render_frames --out data/frames --shift {shift['strength']:g}",
    )
    weighting = class_weighting_name(config.get("class_weighting", True))
    if shift["strength"] > 0:
        origin = (
            f"**source domain**: `DomainShift(strength={shift['strength']:g}, seed={shift['seed']}"
            f"{', systematic=True' if shift.get('systematic') else ''})` apartments that no split"
            " uses, through the source camera; the agent's apartments (target domain) never appear in training"
        )
    else:
        origin = "train scenes: the target domain itself (no shift)"
    lines = [
        f"# {name}",
        "",
        f"- Architecture: `{MODELS[name]}` ({'RGB-D, a depth encoder fused into the RGB encoder by addition' if 'rgbd' in name else 'RGB only'}),"
        f" stage widths {config['widths']}, {record['parameters']:,} parameters.",
        f"- Classes: the env's {len(CATEGORIES)} categories (void included).",
        f"- Data: {record['frames']['train']} training frames ({origin}), monitored on val-scene frames;"
        f" frame sets from `{render_command}`"
        f" ({sets} frames).",
        "- Training: `"
        + record.get(
            "command",
            f"python -m objnav_env.pipelines.train_perception --model {name} --epochs {config['epochs']}"
            f"{_WEIGHTING_FLAGS[weighting]}",
        )
        + "`,"
        f" seed {config['seed']}, batch {config['batch_size']}, random {config['crop'][0]}×{config['crop'][1]} crops,"
        f" AdamW lr {config['learning_rate']} one-cycle, weight decay {config['weight_decay']:g},"
        f" class weighting {weighting},"
        f" {config['threads']} CPU thread(s):"
        f" {record['train_seconds'] / 60:.1f} min on the 2-core development machine.",
        f"- Calibration: T = {report['temperature']:.3f} (NLL on {report['pixels']:,} pixels of target-domain"
        f" calibration apartments that no split uses);"
        f" on val-scene test pixels ECE {100 * report['ece_before']:.1f}% → {100 * report['ece_after']:.1f}%,"
        f" uECE {100 * report['uece_before']:.1f}% → {100 * report['uece_after']:.1f}%.",
        f"- Test mIoU (valid-depth pixels, val scenes): {report['mean_iou']}",
        f"- Errors on val scenes: target recall by depth {report['target_recall_by_depth']},"
        f" precision by depth {report.get('target_precision_by_depth', {})};"
        f" {100 * report['false_target_pixels']:.1f}% of non-target pixels predicted as a target;"
        f" wrong pixels with p > 0.9: {report['overconfident_errors']}.",
        "",
        "| class | IoU |",
        "|---|---|",
        *(
            f"| {c} | {'' if v is None else f'{v:.3f}'} |"
            for c, v in report["per_class_iou"].items()
        ),
        "",
        "| target | precision | recall |",
        "|---|---|---|",
        *(f"| {c} | {v['precision']} | {v['recall']} |" for c, v in report["targets"].items()),
        "",
        "Learning curve (epoch, mean loss, monitored test mIoU): "
        + "; ".join(f"{e['epoch']}: {e['loss']}, {e['test_miou']}" for e in record["epochs"]),
    ]
    path = (out or weights) / f"{name}.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def _round(value: float) -> float | None:
    return None if not np.isfinite(value) else round(float(value), 4)


def format_report(report: dict) -> str:
    lines = [f"{'model':10s} {'T':>6s} {'ECE':>14s} {'uECE':>14s} {'mIoU':>6s} {'pixels':>9s}"]
    lines.append(
        f"{report['model']:10s} {report['temperature']:6.2f} "
        f"{100 * report['ece_before']:6.1f}→{100 * report['ece_after']:5.1f}% "
        f"{100 * report['uece_before']:6.1f}→{100 * report['uece_after']:5.1f}% "
        f"{report['mean_iou'] or 0:6.3f} {report['pixels']:9d}"
    )
    lines.append(
        "per-class IoU: "
        + ", ".join(f"{c} {v:.2f}" for c, v in report["per_class_iou"].items() if v is not None)
    )
    lines.append(
        "target recall by depth: "
        + ", ".join(f"{k} {v}" for k, v in report["target_recall_by_depth"].items())
    )
    lines.append(
        "target precision by depth: "
        + ", ".join(f"{k} {v}" for k, v in report["target_precision_by_depth"].items())
    )
    lines.append(
        f"non-target pixels predicted as a target: {report['false_target_pixels']}; wrong pixels with p > 0.9: "
        f"{report['overconfident_errors']['before']} before, {report['overconfident_errors']['after']} after scaling"
    )
    lines.append(
        "targets (precision/recall): "
        + ", ".join(
            f"{c} {v['precision'] or 0:.2f}/{v['recall'] or 0:.2f}"
            for c, v in report["targets"].items()
        )
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(
        description="Fit a perception model's temperature and report calibration."
    )
    parser.add_argument("--model", required=True, help="shipped model name, e.g. seg_rgbd")
    parser.add_argument("--frames", type=Path, default=Path("data/frames"))
    parser.add_argument(
        "--report",
        type=Path,
        default=None,
        help="report JSON (default results/calibration_<model>.json)",
    )
    parser.add_argument(
        "--weights",
        type=Path,
        default=WEIGHTS_DIR,
        help="folder of the weights (default: the shipped one)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        help="folder of <model>.calibration.json and the model card <model>.md "
        "(default: the report's folder)",
    )
    add_update_shipped(parser, "<model>.calibration.json and <model>.md beside --weights")
    args = parser.parse_args(argv)
    report_path = args.report or RESULTS_DIR / f"calibration_{args.model}.json"
    out = output_path(
        parser, args.out, args.update_shipped, shipped=args.weights, default=report_path.parent
    )
    report = calibrate(args.model, args.frames, report_path, args.weights, out=out)
    card = write_model_card(report, args.weights, args.frames, out=out)
    print(format_report(report))
    print(f"model card: {card}")
    calibration = out / f"{args.model}.calibration.json"
    print(f"wrote {report_path}, {report_path.with_suffix('.png')} and {calibration}")


if __name__ == "__main__":
    main()
