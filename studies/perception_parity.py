"""Each learned model on the same test frames drawn by two renderers: mIoU and ECE side by side.

Example:
    python -m studies.perception_parity --out docs/results/perception_renderer_parity.json

Renders the val-scene test frames (expert trajectories and random poses, the poses of
``render_frames``' test set for the same seed and counts) once with TinyRenderer, the renderer
every shipped model was trained and calibrated on, and once with ``gl``. For each model it
reports mIoU (valid-depth pixels) and ECE before and after its shipped temperature on both,
and the differences; the suite asks them to stay within 2 points. Nothing of the models is
written.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from objnav_env.core.categories import CATEGORIES
from objnav_env.perception import LEARNED_MODELS
from objnav_env.perception.calibration import ece, per_class_iou
from objnav_env.perception.learned import LearnedSegmentation
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.calibrate_perception import sampled_logits
from objnav_env.pipelines.render_frames import FrameSet, render_set

#: Renderers compared: the reference first.
RENDERERS = ("tiny", "gl")
#: The largest allowed difference, points (mIoU × 100, ECE in %).
TOLERANCE = 2.0


def model_quality(name: str, frames: FrameSet, seed: int = 0) -> dict[str, float]:
    """mIoU and ECE (T = 1 and the shipped T) of model ``name`` on ``frames``, in points."""
    model = LearnedSegmentation(name)
    logits, labels, predictions = sampled_logits(model, frames, np.random.default_rng(seed))
    valid = frames.depth > 0
    iou = per_class_iou(
        np.where(valid, predictions, 0), np.where(valid, frames.semantic, 0), len(CATEGORIES)
    )
    temperature = model.fitted_temperature()
    return {
        "mIoU": 100 * float(np.nanmean(iou[1:])),
        "ECE": 100 * ece(logits, labels),
        "ECE_calibrated": 100 * ece(logits, labels, temperature),
    }


def compare(models: list[str], episodes: int, random_frames: int, seed: int) -> dict:
    """Render the test frames with both renderers and measure every model on each."""
    sets = {
        r: render_set("val", None, episodes, random_frames, seed, (160, 120), renderer=r)
        for r in RENDERERS
    }
    reference, other = RENDERERS
    same_ids = float((sets[reference].semantic == sets[other].semantic).mean())
    rows = []
    for name in models:
        quality = {r: model_quality(name, frames, seed) for r, frames in sets.items()}
        difference = {k: quality[other][k] - quality[reference][k] for k in quality[reference]}
        rows.append(
            {
                "model": name,
                **{f"{k}_{r}": round(v, 2) for r in RENDERERS for k, v in quality[r].items()},
                **{f"{k}_difference": round(v, 2) for k, v in difference.items()},
                "within_tolerance": bool(all(abs(v) <= TOLERANCE for v in difference.values())),
            }
        )
    return {
        "frames": len(sets[reference]),
        "semantic_pixels_equal": round(same_ids, 6),
        "tolerance_points": TOLERANCE,
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=list(LEARNED_MODELS), choices=LEARNED_MODELS)
    parser.add_argument(
        "--episodes", type=int, default=40, help="expert trajectories (render_frames' test set: 40)"
    )
    parser.add_argument(
        "--random", type=int, default=800, help="random-pose frames (render_frames' test set: 800)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="write the table as JSON")
    args = parser.parse_args(argv)
    result = compare(args.models, args.episodes, args.random, args.seed)
    print(
        f"{result['frames']} frames; semantic pixels equal: {result['semantic_pixels_equal']:.4%}"
    )
    print(
        f"{'model':20s} {'mIoU tiny':>9s} {'mIoU gl':>8s} {'ECE tiny':>9s} {'ECE gl':>7s} {'ECE(T) tiny':>11s} {'ECE(T) gl':>9s}  ok"
    )
    for row in result["rows"]:
        print(
            f"{row['model']:20s} {row['mIoU_tiny']:9.2f} {row['mIoU_gl']:8.2f} {row['ECE_tiny']:9.2f} {row['ECE_gl']:7.2f} "
            f"{row['ECE_calibrated_tiny']:11.2f} {row['ECE_calibrated_gl']:9.2f}  {'yes' if row['within_tolerance'] else 'NO'}"
        )
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
