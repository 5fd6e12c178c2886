"""Sweep how overconfident a segmentation model gets: capacity, training length, regularisation, data.

Example:
    python -m studies.perception_sweep --spec objnav_env/perception/sweeps/overconfidence.json \\
        --out results/perception_sweep

A spec is a JSON object: ``frames`` (the default frame folder, ``render_frames``' output) and
``variants``, a list of :class:`~objnav_env.pipelines.train_perception.TrainConfig` fields plus
``name`` and, optionally, ``frames`` (e.g. a folder rendered with fewer ``--source-scenes``).
Each variant is trained once (``<out>/<name>.pt``; resumable per epoch from
``<out>/checkpoints``), and every snapshot along its schedule (``snapshots``, plus the last
epoch) is calibrated as ``calibrate_perception`` does: the temperature is fitted on the
target-domain calibration frames, and T, ECE and uECE before and after scaling, mIoU and the
target categories' precision and recall are measured on the target-domain test frames.

Writes ``<out>/sweep.json`` (one row per snapshot), ``<out>/sweep.md`` (the table) and
``<out>/ece_vs_miou.png``. The same command after a kill goes on where it stopped: trained
variants and calibrated snapshots are not redone.

``--ship VARIANT=MODEL`` makes a finished variant a shipped perception model: its weights and
training record go to ``perception/weights/<MODEL>.*`` (the record names the sweep command
that trains it), and it is calibrated there on the variant's frames, with its model card, as
``calibrate_perception --update-shipped`` does. ``MODEL`` must be registered
(:data:`~objnav_env.perception.networks.MODELS`, for its architecture).
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.perception.learned import WEIGHTS_DIR
from objnav_env.perception.networks import MODELS
from objnav_env.pipelines._outputs import RESULTS_DIR
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.calibrate_perception import calibrate, write_model_card
from objnav_env.pipelines.train_perception import TrainConfig, train

#: The regime of the paper's EMSANet that issue-level targets ask for (T, ECE in fractions).
PAPER_REGIME = {
    "temperature": 2.5,
    "ece_before": 0.20,
    "ece_after": 0.06,
    "uece_drop": 0.10,
    "mean_iou": 0.376,
}


def load_spec(path: Path) -> tuple[Path, list[tuple[TrainConfig, Path]]]:
    """The spec's default frame folder and its variants as (config, frames folder).

    Raises:
        ValueError: the spec is not valid JSON, lacks ``variants``, repeats a name, or a
            variant's settings are invalid (the message names the variant).
    """
    try:
        spec = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"sweep spec {path}: {error}") from None
    if not isinstance(spec, dict) or not isinstance(spec.get("variants"), list):
        raise ValueError(f"sweep spec {path}: needs a 'variants' list")
    default_frames = Path(spec.get("frames", "data/frames"))
    variants, names = [], set()
    for index, entry in enumerate(spec["variants"]):
        if not isinstance(entry, dict):
            raise ValueError(f"sweep spec {path}: variant {index} must be an object")
        entry = dict(entry)
        name = entry.get("name")
        if not isinstance(name, str) or not name or name in names:
            raise ValueError(f"sweep spec {path}: variant {index} needs a new, non-empty 'name'")
        names.add(name)
        frames = Path(entry.pop("frames", default_frames))
        try:
            variants.append((TrainConfig(**entry), frames))
        except (TypeError, ValueError) as error:
            raise ValueError(f"sweep spec {path}: variant {name!r}: {error}") from None
    return default_frames, variants


def snapshot_names(config: TrainConfig) -> list[tuple[int, str]]:
    """(epoch, weights name) of every model a variant leaves: its snapshots and the last epoch."""
    epochs = sorted(set(config.snapshots) - {config.epochs})
    return [(e, f"{config.output_name}_e{e}") for e in epochs] + [
        (config.epochs, config.output_name)
    ]


def sweep_row(config: TrainConfig, epoch: int, frames: Path, report: dict, record: dict) -> dict:
    """One table row from a snapshot's calibration report and its variant's training record."""
    targets = report["targets"]
    precision = [
        targets[c]["precision"] for c in TARGET_CATEGORIES if targets[c]["precision"] is not None
    ]
    recall = [targets[c]["recall"] for c in TARGET_CATEGORIES if targets[c]["recall"] is not None]
    seconds = next((e["seconds"] for e in record["epochs"] if e["epoch"] == epoch), None)
    row = {
        "variant": config.output_name,
        "architecture": config.network,
        "widths": list(config.widths),
        "parameters": record["parameters"],
        "epoch": epoch,
        "weight_decay": config.weight_decay,
        "label_smoothing": config.label_smoothing,
        "augment": config.augment,
        "class_weighting": config.class_weighting,
        "frames": str(frames),
        "train_frames": record["frames"]["train"],
        "temperature": report["temperature"],
        "ece_before": report["ece_before"],
        "ece_after": report["ece_after"],
        "uece_before": report["uece_before"],
        "uece_after": report["uece_after"],
        "mean_iou": report["mean_iou"],
        "target_precision": round(float(np.mean(precision)), 4) if precision else None,
        "target_recall": round(float(np.mean(recall)), 4) if recall else None,
        "train_seconds": seconds,
    }
    row["paper_regime"] = in_paper_regime(row)
    return row


def in_paper_regime(row: dict[str, Any]) -> bool:
    """T ≥ 2.5, ECE ≥ 20 % before and ≤ 6 % after scaling, uECE down ≥ 10 points, mIoU ≥ 0.376."""
    r = PAPER_REGIME
    return bool(
        row["temperature"] >= r["temperature"]
        and row["ece_before"] >= r["ece_before"]
        and row["ece_after"] <= r["ece_after"]
        and row["uece_before"] - row["uece_after"] >= r["uece_drop"]
        and (row["mean_iou"] or 0.0) >= r["mean_iou"]
    )


#: Class weightings as the table writes them.
_WEIGHTS_SHORT = {"none": "none", "inverse_sqrt": "1/√f", "median_frequency": "median freq."}


def sweep_markdown(rows: list[dict[str, Any]]) -> str:
    """The sweep table (percent for ECE, uECE, precision and recall)."""

    def pct(value: float | None) -> str:
        return "–" if value is None else f"{100 * value:.1f}"

    lines = [
        "| variant | architecture | params | epoch | wd | ls | aug | class weights | train frames "
        "| T | ECE before → after | uECE before → after | mIoU | target P / R | paper regime |",
        "|---|---|---:|---:|---:|---:|---|---|---:|---:|---|---|---:|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {r['architecture']} | {r['parameters'] / 1e6:.2f} M | {r['epoch']} "
            f"| {r['weight_decay']:g} | {r['label_smoothing']:g} "
            f"| {'yes' if r['augment'] else 'no'} | {_WEIGHTS_SHORT[r['class_weighting']]} "
            f"| {r['train_frames']} "
            f"| {r['temperature']:.2f} | {pct(r['ece_before'])} → {pct(r['ece_after'])} "
            f"| {pct(r['uece_before'])} → {pct(r['uece_after'])} | {r['mean_iou']:.3f} "
            f"| {pct(r['target_precision'])} / {pct(r['target_recall'])} "
            f"| {'yes' if r['paper_regime'] else 'no'} |"
        )
    return "\n".join(lines)


def plot_sweep(rows: list[dict[str, Any]], path: Path) -> None:
    """ECE before scaling against mIoU, one line per variant along its snapshots, with the
    paper's regime (ECE ≥ 20 %, mIoU ≥ 0.376) shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    ax.axhspan(100 * PAPER_REGIME["ece_before"], 100, color="0.95", zorder=0)
    ax.axvline(PAPER_REGIME["mean_iou"], color="0.6", linestyle=":", linewidth=1)
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    colours = plt.get_cmap("tab20")
    for index, variant in enumerate(variants):
        points = sorted((r for r in rows if r["variant"] == variant), key=lambda r: r["epoch"])
        x = [r["mean_iou"] for r in points]
        y = [100 * r["ece_before"] for r in points]
        ax.plot(x, y, marker="os^D"[index // 10 % 4], color=colours(index % 20), label=variant)
        ax.annotate(
            f"e{points[-1]['epoch']}",
            (x[-1], y[-1]),
            fontsize=7,
            xytext=(3, 3),
            textcoords="offset points",
        )
    low, high = ax.get_xlim()
    ax.fill_between(
        [PAPER_REGIME["mean_iou"], max(high, PAPER_REGIME["mean_iou"] + 0.01)],
        100 * PAPER_REGIME["ece_before"],
        100,
        color="0.85",
        zorder=0,
    )
    ax.set_xlim(low, high)
    ax.set_xlabel("mIoU (target-domain test frames)")
    ax.set_ylabel("ECE before temperature scaling (%)")
    ax.set_ylim(0, max(35.0, max(100 * r["ece_before"] for r in rows) + 5))
    ax.set_title(
        "Perception sweep: dark = the paper's EMSANet regime (ECE ≥ 20 %, mIoU ≥ 0.376)",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_sweep(
    spec: Path, out: Path, threads: int = 2, only: tuple[str, ...] = ()
) -> list[dict[str, Any]]:
    """Train and calibrate the variants of ``spec`` not done yet; returns every finished row.

    Args:
        spec: the sweep spec (see the module docstring).
        out: the output folder.
        threads: torch CPU threads.
        only: names of the variants to train now (empty: all). Variants left out are not
            trained, but their rows are reported if an earlier run finished them, so a sweep
            can be spread over sessions or processes.

    Raises:
        ValueError: the spec is invalid, or ``only`` names a variant it lacks.
    """
    _, variants = load_spec(spec)
    unknown = set(only) - {config.output_name for config, _ in variants}
    if unknown:
        known = ", ".join(config.output_name for config, _ in variants)
        raise ValueError(f"unknown variant(s) {', '.join(sorted(unknown))}; the spec has {known}")
    torch.set_num_threads(threads)
    out.mkdir(parents=True, exist_ok=True)
    for config, frames in variants:
        record_path = out / f"{config.output_name}.train.json"
        if (not only or config.output_name in only) and not record_path.is_file():
            started = time.perf_counter()
            # The record states the threads it trained with (the spec's variants leave them out).
            trained = replace(config, threads=threads)
            train(trained, frames, out, resume=True, checkpoint_dir=out / "checkpoints")
            print(f"trained {config.output_name} in {time.perf_counter() - started:.0f} s")
    # Rows are collected after training, so that variants another process finished meanwhile
    # are reported too.
    rows = []
    for config, frames in variants:
        record_path = out / f"{config.output_name}.train.json"
        if not record_path.is_file():
            continue
        record = json.loads(record_path.read_text())
        for epoch, name in snapshot_names(config):
            report_path = out / "reports" / f"{name}.json"
            if not report_path.is_file():
                calibrate(name, frames, report_path, weights=out, out=out / "reports")
            rows.append(
                sweep_row(config, epoch, frames, json.loads(report_path.read_text()), record)
            )
        (out / "sweep.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "sweep.md").write_text(sweep_markdown(rows) + "\n")
    if rows:
        plot_sweep(rows, out / "ece_vs_miou.png")
    return rows


def ship_variant(
    spec: Path,
    out: Path,
    variant: str,
    model: str,
    weights: Path = WEIGHTS_DIR,
    report_path: Path | None = None,
) -> dict[str, Any]:
    """Make the finished ``variant`` of ``spec`` (trained into ``out``) the shipped ``model``.

    Copies its weights, writes its training record with the command that trains it, and
    calibrates it on the variant's own frames into ``weights`` with the model card; returns
    the calibration report (also written to ``report_path``, default
    ``results/calibration_<model>.json``).

    Raises:
        ValueError: ``model`` is not registered, its architecture differs from the variant's,
            or ``variant`` is not in the spec.
        FileNotFoundError: the variant has not finished training in ``out``.
    """
    _, variants = load_spec(spec)
    found = {config.output_name: (config, frames) for config, frames in variants}
    if variant not in found:
        raise ValueError(f"unknown variant {variant!r}; the spec has {', '.join(found)}")
    config, frames = found[variant]
    if model not in MODELS:
        raise ValueError(
            f"model {model!r} is not registered; add it to MODELS in "
            "objnav_env/perception/networks.py (and LEARNED_MODELS) first"
        )
    if MODELS[model] != config.network:
        raise ValueError(
            f"model {model!r} is a {MODELS[model]}, but variant {variant!r} trains a {config.network}"
        )
    record_path = out / f"{variant}.train.json"
    if not record_path.is_file() or not (out / f"{variant}.pt").is_file():
        raise FileNotFoundError(
            f"{record_path}: variant {variant!r} has not finished; train it with "
            f"`python -m studies.perception_sweep --spec {spec} --out {out} --only {variant}`"
        )
    record = json.loads(record_path.read_text())
    record["command"] = (
        f"python -m studies.perception_sweep --spec {spec} --threads 1 --out {out} --only {variant}"
    )
    weights.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(out / f"{variant}.pt", weights / f"{model}.pt")
    (weights / f"{model}.train.json").write_text(json.dumps(record, indent=1) + "\n")
    report_path = report_path or RESULTS_DIR / f"calibration_{model}.json"
    report = calibrate(model, frames, report_path, weights=weights, out=weights)
    write_model_card(report, weights, frames, out=weights)
    return report


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--spec", type=Path, required=True, help="sweep spec JSON")
    parser.add_argument(
        "--out",
        type=Path,
        default=RESULTS_DIR / "perception_sweep",
        help=f"output folder (default {RESULTS_DIR / 'perception_sweep'})",
    )
    parser.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    parser.add_argument(
        "--only",
        default="",
        help="comma-separated variant names to train now (default: all); finished rows of "
        "the others are still reported",
    )
    parser.add_argument(
        "--ship",
        metavar="VARIANT=MODEL",
        help="instead of sweeping, make the finished VARIANT the shipped perception MODEL"
        " (weights, record, calibration and card in perception/weights/)",
    )
    args = parser.parse_args(argv)
    only = tuple(name for name in args.only.split(",") if name)
    try:
        if args.ship:
            variant, equals, model = args.ship.partition("=")
            if not (variant and equals and model):
                raise ValueError(f"--ship wants VARIANT=MODEL, got {args.ship!r}")
            torch.set_num_threads(args.threads)
            report = ship_variant(args.spec, args.out, variant, model)
            print(
                f"shipped {variant} as {model}: T {report['temperature']:.2f}, ECE"
                f" {100 * report['ece_before']:.1f}% -> {100 * report['ece_after']:.1f}%,"
                f" mIoU {report['mean_iou']:.3f}; weights, calibration and card in {WEIGHTS_DIR}"
            )
            return
        rows = run_sweep(args.spec, args.out, args.threads, only)
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    print(sweep_markdown(rows))
    print(f"wrote {args.out / 'sweep.json'}, sweep.md and ece_vs_miou.png")


if __name__ == "__main__":
    main()
