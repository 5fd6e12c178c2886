"""Per-episode ObjectNav metrics and their averages.

:data:`METRICS` is the one table of them: each metric's per-episode key (in records and the
env's ``info``), its results-table column, scale, unit and meaning. The docs' metric table is
:func:`metrics_markdown`. Rates are 0/1 per episode and percent in tables; the detection
counts of :mod:`objnav_env.mapping.detections` are averaged per episode.

The *telemetry* (:data:`TELEMETRY_KEYS`, from :mod:`objnav_env.mapping.telemetry`) says
when the goal was in view, mapped and accepted and what a found decision accepted; it is
in every record and ``info`` but in no table column (the failure breakdown,
:mod:`objnav_env.evaluation.failures`, reads it). Its step values are -1 where the event
never happened.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np


@dataclass
class EpisodeTracker:
    """Accumulates what the metrics need over one episode.

    Attributes:
        shortest_path: geodesic start-to-goal distance ℓ, metres.
        path_length: distance travelled so far, metres.
        found: whether a found decision was raised.
        success: whether it was correct.
    """

    shortest_path: float
    path_length: float = 0.0
    found: bool = False
    success: bool = False

    def metrics(self, distance_to_goal: float) -> dict[str, float]:
        """The episode's metrics, given the final geodesic distance to the goal (metres)."""
        ell = max(self.shortest_path, 1e-6)
        efficiency = ell / max(ell, self.path_length)
        soft_success = (
            max(0.0, 1.0 - distance_to_goal / ell) if np.isfinite(distance_to_goal) else 0.0
        )
        return {
            "success": float(self.success),
            "found_false_positive": float(self.found and not self.success),
            "found_false_negative": float(not self.found),
            "spl": float(self.success) * efficiency,
            "soft_spl": soft_success * efficiency,
            "distance_to_goal": float(distance_to_goal),
            "path_length": float(self.path_length),
        }


@dataclass(frozen=True)
class Metric:
    """One episode metric: its key in episode records and ``info``, and its table column.

    Attributes:
        key: the per-episode key (``info[key]``, ``info["metrics"][key]``, results records).
        column: the results-table column of its mean over episodes, or None (records only).
        scale: factor from the per-episode value to the column (100 for rates in percent).
        unit: unit of the column (of the per-episode value when there is no column).
        description: what it measures, for the docs.
        standard_error: the table also gets ``<column>_se``, the standard error of the mean.
        telemetry: part of the per-episode telemetry (records and ``info`` only).
        text: the value is a string (else a float).
    """

    key: str
    column: str | None
    scale: float
    unit: str
    description: str
    standard_error: bool = False
    telemetry: bool = False
    text: bool = False


#: Every episode metric. Adding one here adds its info key, its table column and its docs row;
#: its producer (the scorer, :class:`EpisodeTracker` or the detection counter) sets the value.
METRICS: tuple[Metric, ...] = (
    Metric(
        "success",
        "SR",
        100.0,
        "%",
        "the found decision was raised and correct",
        standard_error=True,
    ),
    Metric("found_false_positive", "FPR", 100.0, "%", "a found decision was raised but wrong"),
    Metric("found_false_negative", "FNR", 100.0, "%", "no found decision within the step limit"),
    Metric(
        "false_detections",
        "FP",
        1.0,
        "per episode",
        "#FP: target clusters mapped where there is no target",
    ),
    Metric(
        "missed_detections",
        "FN",
        1.0,
        "per episode",
        "#FN: target instances seen but never mapped as the target",
    ),
    Metric(
        "spl",
        "SPL",
        100.0,
        "%",
        "success weighted by shortest path / path length",
        standard_error=True,
    ),
    Metric("soft_spl", "SoftSPL", 100.0, "%", "SPL with progress towards the goal for success"),
    Metric(
        "distance_to_goal",
        "DTG",
        1.0,
        "m",
        "geodesic distance to the nearest view point at the end",
    ),
    Metric("path_length", None, 1.0, "m", "distance travelled"),
    Metric(
        "first_seen",
        None,
        1.0,
        "step",
        "first step with the goal in view (>= 20 px with valid depth at 160 x 120; -1 never)",
        telemetry=True,
    ),
    Metric("seen_steps", None, 1.0, "steps", "steps with the goal in view", telemetry=True),
    Metric(
        "path_to_first_seen",
        None,
        1.0,
        "m",
        "distance travelled when the goal was first in view (-1 never)",
        telemetry=True,
    ),
    Metric(
        "first_mapped",
        None,
        1.0,
        "step",
        "first step the map shows a cell of a goal instance as the target (-1 never)",
        telemetry=True,
    ),
    Metric(
        "first_true",
        None,
        1.0,
        "step",
        "first step a goal cell would pass the found decision (-1 never)",
        telemetry=True,
    ),
    Metric(
        "first_false",
        None,
        1.0,
        "step",
        "first step a cell outside every goal would pass the found decision (-1 never)",
        telemetry=True,
    ),
    Metric(
        "decided_step", None, 1.0, "step", "step of the found decision (-1 none)", telemetry=True
    ),
    Metric(
        "accepted_instance",
        None,
        1.0,
        "instance id",
        "GT instance under the accepted cells (0 structure, -1 no decision)",
        telemetry=True,
    ),
    Metric(
        "accepted_category",
        None,
        1.0,
        "category",
        "GT category under the accepted cells ('' no decision)",
        telemetry=True,
        text=True,
    ),
    Metric(
        "views_of_accepted",
        None,
        1.0,
        "frames",
        "frames up to the decision with the accepted object in view (-1 none or structure)",
        telemetry=True,
    ),
)

#: The per-episode keys, in table order.
METRIC_KEYS: tuple[str, ...] = tuple(metric.key for metric in METRICS)

#: The per-episode telemetry keys (records and ``info`` only).
TELEMETRY_KEYS: tuple[str, ...] = tuple(metric.key for metric in METRICS if metric.telemetry)

#: The per-episode keys whose values are strings (``info`` holds them at its top level only).
TEXT_KEYS: tuple[str, ...] = tuple(metric.key for metric in METRICS if metric.text)

#: The per-episode keys whose values are floats (``info["metrics"]``).
NUMERIC_METRIC_KEYS: tuple[str, ...] = tuple(m.key for m in METRICS if not m.text)

#: Summary column → (per-episode key, scale). Rates are in percent.
SUMMARY_COLUMNS: dict[str, tuple[str, float]] = {
    m.column: (m.key, m.scale) for m in METRICS if m.column
}

#: Columns that also get their standard error over episodes (``SR_se``, ``SPL_se``).
STANDARD_ERRORS: tuple[str, ...] = tuple(m.column for m in METRICS if m.column and m.standard_error)


def metrics_markdown() -> str:
    """The metric table of the docs (``docs/evaluation.md``), from :data:`METRICS`."""
    lines = ["| Column | Episode key | Unit | Meaning |", "|---|---|---|---|"]
    for metric in METRICS:
        column = (
            f"`{metric.column}`" + (f" (± `{metric.column}_se`)" if metric.standard_error else "")
            if metric.column
            else "—"
        )
        lines.append(f"| {column} | `{metric.key}` | {metric.unit} | {metric.description} |")
    return "\n".join(lines)


def summarize(episodes: Iterable[Mapping[str, float]]) -> dict[str, float]:
    """Average per-episode metrics into a table row (rates and SPL in percent, DTG in metres),
    with the standard error of the mean of SR and SPL (``SR_se``, ``SPL_se``, same units)."""
    records = list(episodes)
    row: dict[str, float] = {"episodes": len(records)}
    for column, (key, scale) in SUMMARY_COLUMNS.items():
        values = np.array([r[key] for r in records if key in r], dtype=np.float64)
        values = values[np.isfinite(values)]
        row[column] = round(float(values.mean()) * scale, 2) if len(values) else float("nan")
        if column in STANDARD_ERRORS:
            se = (
                float(values.std(ddof=1) / np.sqrt(len(values))) * scale
                if len(values) > 1
                else float("nan")
            )
            row[f"{column}_se"] = round(se, 2)
    return row
