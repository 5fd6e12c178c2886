"""Figures of the paper: the perception gap bar chart (Fig. 1), its RL table as bars and map
triptychs (Fig. 4).

Example (combine result files of several perception models):
    python -m objnav_env.evaluation.plots results/sp_*.json --out docs/perception_gap.png
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from objnav_env.envs.rendering import PALETTE
from objnav_env.evaluation.failures import CLASS_DESCRIPTIONS, FAILURE_CLASSES
from objnav_env.mapping.methods.configs import PAPER_ROWS

#: Bars per perception model: label → method keys, the first one a model has is drawn
#: (label-only models have no weighted averaging; their best label method stands in).
GAP_BARS = (
    ("one-step (latest)", ("latest",)),
    (
        "aggregated (weighted averaging; skill fusion for label-only models)",
        ("weighted_averaging", "skill_fusion"),
    ),
)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_perception_gap(rows: Sequence[dict[str, Any]], path: Path, metric: str = "SR") -> None:
    """Fig. 1: per perception model, ``metric`` of the one-step map, the aggregated map, and
    ground-truth semantics (the ground_truth row), from result rows of one policy (its name,
    checkpoint and tuning are the title)."""
    policies = list(dict.fromkeys(policy_label(r).replace("\n", " ") for r in rows))
    if len(policies) > 1:
        raise ValueError(
            f"rows of several policies ({', '.join(policies)}); draw one per chart, or all of one perception model with --policies"
        )
    plt = _pyplot()
    by_method = {(r["perception"], r["method"]): r[metric] for r in rows}
    truth = [r[metric] for r in rows if r["method"] == "ground_truth"]
    models = sorted({r["perception"] for r in rows if r["perception"] != "gt"})
    if not models:
        raise ValueError("no learned-perception rows to plot")
    fig, ax = plt.subplots(figsize=(2.5 + 1.8 * len(models), 3.4))
    width = 0.8 / (len(GAP_BARS) + 1)
    x = np.arange(len(models))
    for i, (label, keys) in enumerate(GAP_BARS):
        values = [
            next((by_method[(m, k)] for k in keys if (m, k) in by_method), np.nan) for m in models
        ]
        bars = ax.bar(x + i * width, values, width, label=label)
        ax.bar_label(bars, fmt="%.0f", fontsize=7)
    if truth:
        ax.bar(
            x + len(GAP_BARS) * width,
            [truth[0]] * len(models),
            width,
            label="ground-truth semantics",
            color="0.6",
        )
    ax.set_xticks(x + width * len(GAP_BARS) / 2, models)
    ax.set_ylabel(f"{metric} (%)")
    ax.set_ylim(0, 118)
    ax.legend(fontsize=7, loc="upper center", ncol=3, frameon=False)
    who = "Shortest-path policy" if policies == ["shortest_path"] else ", ".join(policies)
    ax.set_title(f"{who}: the perception gap", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def policy_label(row: dict[str, Any]) -> str:
    """A result row's policy as a figure label: the policy, its checkpoint, its tuning."""
    label = row.get("checkpoint") or row["policy"]
    if row.get("tuning", "shortest_path") != "shortest_path":
        label += f"\n({row['tuning']} tuning)"
    return label


def plot_policy_gap(
    rows: Sequence[dict[str, Any]], path: Path, perception: str, metric: str = "SR"
) -> None:
    """Fig. 1 for searching policies: per policy (checkpoint, tuning), ``metric`` with
    ground-truth semantics, the one-step map and the aggregated map of ``perception``, with
    standard-error bars where the rows carry them (``<metric>_se``). Horizontal bars, one
    group per policy holding only the bars it has rows for."""
    plt = _pyplot()
    policies = list(dict.fromkeys(policy_label(r) for r in rows if r["perception"] == perception))
    if not policies:
        raise ValueError(f"no rows with perception {perception!r} to plot")
    bars = [("ground-truth semantics", "gt", ("ground_truth",))] + [
        (label, perception, keys) for label, keys in GAP_BARS
    ]
    lookup = {(policy_label(r), r["perception"], r["method"]): r for r in rows}
    groups = []
    for policy in policies:
        found = [
            next((lookup[(policy, model, k)] for k in keys if (policy, model, k) in lookup), None)
            for _, model, keys in bars
        ]
        groups.append((policy, [(i, r) for i, r in enumerate(found) if r is not None]))
    series = [
        (label, "0.6" if model == "gt" else f"C{i - 1}") for i, (label, model, _) in enumerate(bars)
    ]
    fig, ax = _barh_figure(plt, groups)
    _, handles = _grouped_barh(ax, groups, series, metric, values=True)
    fig.suptitle(
        f"Searching policies with {perception}: ground truth, one-step and aggregated maps",
        fontsize=11,
    )
    _save_barh(plt, fig, ax, path, metric, handles)


def _barh_figure(
    plt: Any, groups: Sequence[tuple[str, Sequence[Any]]], bar_inches: float = 0.24
) -> tuple[Any, Any]:
    """A figure 8 inches wide, tall enough for :func:`_grouped_barh` of ``groups`` with bars
    ``bar_inches`` thick."""
    bars = sum(len(members) for _, members in groups)
    height = 1.8 + bar_inches * (bars + 0.6 * len(groups))
    return plt.subplots(figsize=(8.0, height), layout="constrained")


def _grouped_barh(
    ax: Any,
    groups: Sequence[tuple[str, Sequence[tuple[int, dict[str, Any]]]]],
    series: Sequence[tuple[str, str]],
    metric: str,
    values: bool = False,
) -> tuple[list[tuple[float, float]], list[Any]]:
    """Horizontal bars, top to bottom: per group (its y tick label, then ``(series index,
    row)`` pairs), one bar per pair in the series' colour, with the row's standard error
    (``<metric>_se``) as an error bar and, with ``values``, its value beside it.

    Returns:
        Each group's (top, bottom) y extent, and one legend handle per series drawn, in
        the order of ``series``.
    """
    y, ticks, spans, handles = 0.0, [], [], {}
    for name, members in groups:
        top = y
        for index, row in members:
            label, colour = series[index]
            value, error = row[metric], row.get(f"{metric}_se", 0.0)
            handles[index] = ax.barh(
                y, value, height=0.85, xerr=error, capsize=2, color=colour, label=label
            )
            if values:
                ax.text(value + error + 1, y, f"{value:.0f}", va="center", fontsize=9)
            y += 1.0
        ticks.append(((top + y - 1) / 2, name))
        spans.append((top - 0.5, y - 0.5))
        y += 0.6
    ax.set_yticks([t for t, _ in ticks], [n for _, n in ticks], fontsize=10)
    ax.set_ylim(y - 0.8, -0.8)  # top to bottom
    return spans, [handles[i] for i in sorted(handles)]


def _save_barh(
    plt: Any, fig: Any, ax: Any, path: Path, metric: str, handles: Sequence[Any]
) -> None:
    """The horizontal bar charts' common finish: a 0-100 % axis with a grid, the legend below
    the axes (one column when its labels are long), saved to ``path``."""
    ax.set_xlabel(f"{metric} (% of episodes)", fontsize=10)
    ax.set_xlim(0, 100)
    ax.tick_params(axis="x", labelsize=9)
    ax.grid(axis="x", color="0.9")
    ax.set_axisbelow(True)
    long = max(len(h.get_label()) for h in handles) > 40
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=1 if long else min(len(handles), 3),
        fontsize=9,
        frameon=False,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def in_paper_order(keys: Iterable[str]) -> list[str]:
    """Distinct method keys in the order of the paper's table rows (keys it lacks last)."""
    rank = {spec.key: i for i, spec in enumerate(PAPER_ROWS)}
    return sorted(dict.fromkeys(keys), key=lambda key: rank.get(key, len(rank)))


def plot_method_bars(
    rows: Sequence[dict[str, Any]],
    path: Path,
    perception: str,
    metric: str = "SR",
    reference: Mapping[str, float] | None = None,
    reference_label: str = "",
) -> None:
    """The RL table as a chart: per method (top to bottom, in the paper's row order), one
    horizontal bar per policy (checkpoint, tuning) that has a row for it, with standard-error
    bars, and optionally a reference value per method key (e.g. the paper's agent) as a
    black tick across the method's bars.

    Args:
        rows: result rows; the ``gt`` rows and those of ``perception`` are drawn.
        reference: method key → ``metric`` value; methods without one get no marker.
    """
    plt = _pyplot()
    drawn_rows = [r for r in rows if r["perception"] in ("gt", perception)]
    if not any(r["perception"] == perception for r in drawn_rows):
        raise ValueError(f"no rows with perception {perception!r} to plot")
    methods = in_paper_order(r["method"] for r in drawn_rows)
    policies = list(dict.fromkeys(policy_label(r) for r in drawn_rows))
    lookup = {(policy_label(r), r["method"]): r for r in drawn_rows}
    groups = [
        (m, [(i, lookup[(p, m)]) for i, p in enumerate(policies) if (p, m) in lookup])
        for m in methods
    ]
    series = [(p.replace("\n", " "), f"C{i}") for i, p in enumerate(policies)]
    fig, ax = _barh_figure(plt, groups, bar_inches=0.17)
    spans, handles = _grouped_barh(ax, groups, series, metric)
    marks = [
        ax.plot(
            [reference[method]] * 2,
            [top, bottom],
            color="black",
            linewidth=2.5,
            zorder=3,
            label=reference_label or "reference",
        )[0]
        for method, (top, bottom) in zip(methods, spans)
        if reference and method in reference
    ]
    fig.suptitle(f"Searching policies with {perception}: every aggregation method", fontsize=11)
    _save_barh(plt, fig, ax, path, metric, handles + marks[:1])


def plot_map_triptych(
    truth_labels: np.ndarray,
    labels: np.ndarray,
    uncertainty: np.ndarray | None,
    explored: np.ndarray,
    false_centres: np.ndarray,
    path: Path,
    title: str = "",
) -> None:
    """Fig. 4: GT semantics | aggregated prediction | map uncertainty (blue 0 → yellow 1),
    false target detections circled. Maps are (H, W) in map cells, row 0 at the bottom."""
    plt = _pyplot()
    panels = 3 if uncertainty is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(3.3 * panels, 3.4))
    rows, cols = np.nonzero(explored)
    if rows.size:
        window = (
            slice(max(rows.min() - 5, 0), rows.max() + 6),
            slice(max(cols.min() - 5, 0), cols.max() + 6),
        )
    else:
        window = (slice(None), slice(None))
    offset = np.array([window[0].start or 0, window[1].start or 0])

    def semantic(image: np.ndarray) -> np.ndarray:
        picture = PALETTE[np.clip(image, 0, len(PALETTE) - 1)].copy()
        picture[~explored] = 255
        return picture[window]

    axes[0].imshow(semantic(truth_labels), origin="lower")
    axes[0].set_title("ground-truth semantics", fontsize=9)
    axes[1].imshow(semantic(labels), origin="lower")
    axes[1].set_title("aggregated prediction", fontsize=9)
    if uncertainty is not None:
        shown = np.where(explored, uncertainty, np.nan)[window]
        image = axes[2].imshow(shown, origin="lower", cmap="viridis", vmin=0, vmax=1)
        axes[2].set_title("map uncertainty", fontsize=9)
        fig.colorbar(image, ax=axes[2], fraction=0.046)
    for ax in axes[1:]:
        for r, c in np.asarray(false_centres).reshape(-1, 2) - offset:
            ax.add_patch(plt.Circle((c, r), 6, fill=False, color="red", linewidth=1.5))
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Plot the perception-gap bar chart from evaluate.py result files."
    )
    parser.add_argument("results", nargs="+", type=Path, help="evaluate.py --out JSON files")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    parser.add_argument("--metric", default="SR", help="column to plot (default SR)")
    figure = parser.add_mutually_exclusive_group()
    figure.add_argument(
        "--policies",
        metavar="PERCEPTION",
        help="draw the searching policies' chart for this perception model instead",
    )
    figure.add_argument(
        "--methods",
        metavar="PERCEPTION",
        help="draw every method's bar per policy for this perception model (the RL table)",
    )
    args = parser.parse_args(argv)
    rows = [row for path in args.results for row in json.loads(path.read_text())["rows"]]
    if args.policies:
        plot_policy_gap(rows, args.out, args.policies, args.metric)
    elif args.methods:
        plot_method_bars(rows, args.out, args.methods, args.metric)
    else:
        plot_perception_gap(rows, args.out, args.metric)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()


#: Bar colours of the failure classes (success green, false decisions reds, misses greys/blues).
FAILURE_COLOURS = {
    "success": "#2ca02c",
    "false_before_seen": "#d62728",
    "false_after_seen": "#ff9896",
    "never_seen": "#7f7f7f",
    "seen_not_mapped": "#c7c7c7",
    "mapped_not_accepted": "#9ecae1",
    "accepted_not_reached": "#3182bd",
}


def plot_failures(
    breakdowns: Mapping[str, Mapping[str, float]], path: Path, title: str = ""
) -> None:
    """Stacked horizontal bars of :func:`~objnav_env.evaluation.failures.failure_breakdown`
    per row (``{label: breakdown}``, drawn top to bottom; a label's lines are joined by
    commas and its episode count added), one segment per failure class, in percent."""
    if not breakdowns:
        raise ValueError("no rows to plot")
    plt = _pyplot()
    labels = list(breakdowns)
    y = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(8.0, 2.6 + 0.55 * len(labels)), layout="constrained")
    left = np.zeros(len(labels))
    for name in FAILURE_CLASSES:
        share = np.array([breakdowns[label][name] for label in labels], dtype=float)
        ax.barh(
            y,
            share,
            left=left,
            height=0.75,
            color=FAILURE_COLOURS[name],
            label=CLASS_DESCRIPTIONS[name],
        )
        for i, value in enumerate(share):
            if value >= 6:
                ax.text(
                    left[i] + value / 2, i, f"{value:.0f}", ha="center", va="center", fontsize=9
                )
        left += share
    ticks = [
        ", ".join(label.split("\n"))
        + (
            f"\n{breakdowns[label]['episodes']:.0f} episodes"
            if "episodes" in breakdowns[label]
            else ""
        )
        for label in labels
    ]
    ax.set_yticks(y, ticks, fontsize=9)
    ax.set_ylim(len(labels) - 0.5, -0.5)  # the first row on top
    ax.set_xlim(0, 100)
    ax.set_xlabel("episodes (%)", fontsize=10)
    ax.tick_params(axis="x", labelsize=9)
    fig.suptitle(title or "Why episodes fail: the outcome of every episode, per row", fontsize=11)
    fig.legend(loc="outside lower center", ncol=2, fontsize=9, frameon=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_exposure(
    breakdowns: Mapping[str, Mapping[str, float]], path: Path, title: str = ""
) -> None:
    """Paired bars per row (``{label: breakdown}`` of
    :func:`~objnav_env.evaluation.failures.failure_breakdown`, drawn in order): the share of
    episodes whose map held an accepted look-alike (``false_exposed``), the share of those
    that ended on one (``false_taken``), and their product, the false-positive rate (a dot)."""
    if not breakdowns:
        raise ValueError("no rows to plot")
    plt = _pyplot()
    labels = list(breakdowns)
    exposed = np.array([breakdowns[label]["false_exposed"] for label in labels], dtype=float)
    taken = np.nan_to_num(
        np.array([breakdowns[label]["false_taken"] for label in labels], dtype=float)
    )
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(2.0 + 1.0 * len(labels), 3.8))
    ax.bar(x - 0.2, exposed, 0.4, color="#9ecae1", label="map held an accepted look-alike")
    ax.bar(x + 0.2, taken, 0.4, color="#de2d26", label="of those, % that ended on it")
    ax.plot(x, exposed * taken / 100, "ko", markersize=4, label="false-positive rate")
    for i in range(len(labels)):
        for offset, value in ((-0.2, exposed[i]), (0.2, taken[i])):
            ax.text(i + offset, value + 1.5, f"{value:.0f}", ha="center", fontsize=7)
    ax.set_xticks(x, labels)
    _save_episode_shares(plt, fig, ax, path, title, top=105)


def _save_episode_shares(plt: Any, fig: Any, ax: Any, path: Path, title: str, top: float) -> None:
    """The failure figures' common finish: a percent-of-episodes axis up to ``top``, the
    legend outside on the right, saved to ``path``."""
    ax.set_ylabel("episodes (%)")
    ax.set_ylim(0, top)
    ax.set_title(title, fontsize=9)
    ax.tick_params(axis="x", labelsize=7)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
