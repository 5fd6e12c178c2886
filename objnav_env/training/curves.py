"""The learning-curve plot of a training run (``curve.png``, and the cards' ``*_curve.png``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def plot_curve(curve: list[dict[str, Any]], path: Path, title: str) -> None:
    """Val SR and SPL against training steps; evaluations with sampled actions (``"actions":
    "sampled"``) are drawn solid, those with the mean action dashed when both occur."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3))
    both = len({p.get("actions", "mean") for p in curve}) == 2
    for mode in ("mean", "sampled"):
        points = [p for p in curve if p.get("actions", "mean") == mode]
        if not points:
            continue
        style = "--" if both and mode == "mean" else "-"
        steps = [p["steps"] for p in points]
        suffix = (" (sampled actions)" if mode == "sampled" else " (mean action)") if both else ""
        ax.plot(
            steps, [p["SR"] for p in points], style, marker="o", color="C0", label=f"val SR{suffix}"
        )
        ax.plot(
            steps,
            [p["SPL"] for p in points],
            style,
            marker="s",
            color="C1",
            label=f"val SPL{suffix}",
        )
    ax.xaxis.set_major_formatter(plt.FuncFormatter(lambda value, _: f"{value / 1000:.0f}k"))
    ax.set_xlabel("PPO environment steps")
    ax.set_ylabel("%")
    ax.set_ylim(0, 100)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
