"""The performance page's chart from a ``benchmarks/performance.py --out`` JSON.

``python benchmarks/plot_performance.py`` (by default from ``docs/results/performance.json`` to
``docs/performance.png``) draws env steps per second (one env, one core) by renderer, resolution and perception, and
PPO training steps per second, each bar labelled with its value, targets as dashed lines.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

#: (row measure pattern, bar label) of the env-step panel, in drawing order.
STEP_BARS = (
    (r"^env\.step 160x120, gt, tiny", "gt, tiny, 160x120"),
    (r"^env\.step 160x120, gt, gl", "gt, gl, 160x120"),
    (r"^env\.step, gt, gl, 640x480", "gt, gl, 640x480 (HD)"),
    (r"^env\.step, gt, tiny, 640x480", "gt, tiny, 640x480 (HD)"),
    (r"^env\.step, noisy \+ weighted_averaging, gl", "noisy + WA, gl"),
    (r"^env\.step, seg_rgb \+ weighted_averaging, gl", "seg_rgb + WA, gl"),
    (r"^env\.step, seg_rgbd \+ weighted_averaging, gl", "seg_rgbd + WA, gl"),
    (r"^env\.step, detector \+ hits_views, gl", "detector + hits/views, gl"),
    (r"^MiniWorld-FourRooms", "Miniworld FourRooms 160x120"),
)
#: Training rows.
TRAIN_BARS = (
    (r"^PPO training \(shipped settings\), 1 env", "PPO, shipped settings, 1 env"),
    (r"^PPO training \(shipped settings\), 2 env", "PPO, shipped settings, 2 envs"),
    (r"^PPO training \(default PPOSettings\), 2 envs", "PPO, default settings, 2 envs"),
    (r"^PPO training \(defaults, vec_env='subproc'\)", "PPO, defaults, SubprocVecEnv"),
    (r"^PPO training \(defaults, 64-px", "PPO, defaults, 64-px crops"),
    (r"^PPO training \(defaults, 128-px", "PPO, defaults, 128-px crops"),
)


def _find(rows: list[dict], pattern: str) -> dict | None:
    return next(
        (
            row
            for row in rows
            if re.search(pattern, row["measure"]) and row.get("value") is not None
        ),
        None,
    )


def _rate(row: dict) -> float:
    """Steps per second of a row given in ms per step or in steps/s."""
    return 1000.0 / row["value"] if row["unit"] == "ms" else row["value"]


def plot(rows: list[dict], out: Path) -> Path:
    """Draw both panels from the benchmark rows into ``out`` (PNG)."""
    figure, (left, right) = plt.subplots(
        1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [2.2, 1]}
    )
    for axis, bars, title in (
        (left, STEP_BARS, "env.step, one env (steps/s)"),
        (right, TRAIN_BARS, "training (env steps/s)"),
    ):
        found = [(label, _find(rows, pattern)) for pattern, label in bars]
        found = [(label, row) for label, row in found if row is not None]
        labels = [label for label, _ in found]
        rates = [_rate(row) for _, row in found]
        colours = [
            "#888888" if "tiny" in label or "Miniworld" in label else "#2b6cb0" for label in labels
        ]
        bars_drawn = axis.barh(labels, rates, color=colours)
        axis.bar_label(bars_drawn, labels=[f"{r:.0f}" for r in rates], padding=3, fontsize=8)
        axis.invert_yaxis()
        axis.set_title(title, fontsize=10)
        axis.tick_params(axis="y", labelsize=8)
        axis.set_xlim(0, max(rates, default=1) * 1.18)
    left.axvline(
        1000 / 3.0, color="#c53030", linestyle="--", linewidth=0.8, label="target: gt step <= 3 ms"
    )
    left.axvline(
        1000 / 6.0,
        color="#dd6b20",
        linestyle=":",
        linewidth=1.0,
        label="target: seg_rgbd + WA <= 6 ms",
    )
    left.legend(fontsize=7, loc="upper right")
    right.axvline(
        250, color="#c53030", linestyle="--", linewidth=0.8, label="target: >= 250 steps/s"
    )
    right.legend(fontsize=7, loc="upper right")
    figure.suptitle(
        "objnav_env on the 2-core CPU machine (grey: reference renderer and Miniworld)", fontsize=10
    )
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=120)
    plt.close(figure)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = Path(__file__).resolve().parents[1]
    parser.add_argument(
        "results",
        type=Path,
        nargs="?",
        default=root / "docs/results/performance.json",
        help="JSON written by benchmarks/performance.py --out",
    )
    parser.add_argument(
        "out", type=Path, nargs="?", default=root / "docs/performance.png", help="PNG to write"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="draw into a temporary file (the benchmark tests' smoke run)",
    )
    args = parser.parse_args()
    rows = json.loads(args.results.read_text())
    if args.quick:
        import tempfile

        args.out = Path(tempfile.mkdtemp()) / "performance.png"
    print(f"plotted {len(rows)} rows")
    print(f"wrote {plot(rows, args.out)}")


if __name__ == "__main__":
    main()
