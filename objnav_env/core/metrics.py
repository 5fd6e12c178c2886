"""Per-episode ObjectNav metrics and their averages.

Per episode: ``success`` (the found decision was correct), ``found_false_positive``
(a found decision was raised but wrong), ``found_false_negative`` (no found decision
within the step limit), ``spl``, ``soft_spl``, ``distance_to_goal`` (geodesic, metres),
and the detection counts ``false_detections`` (#FP) and ``missed_detections`` (#FN) of
:mod:`objnav_env.mapping.detections` (averaged per episode, not percent).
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
        soft_success = max(0.0, 1.0 - distance_to_goal / ell) if np.isfinite(distance_to_goal) else 0.0
        return {
            "success": float(self.success),
            "found_false_positive": float(self.found and not self.success),
            "found_false_negative": float(not self.found),
            "spl": float(self.success) * efficiency,
            "soft_spl": soft_success * efficiency,
            "distance_to_goal": float(distance_to_goal),
            "path_length": float(self.path_length),
        }


#: Summary column → (per-episode key, scale). Rates are in percent.
SUMMARY_COLUMNS: dict[str, tuple[str, float]] = {
    "SR": ("success", 100.0),
    "FPR": ("found_false_positive", 100.0),
    "FNR": ("found_false_negative", 100.0),
    "FP": ("false_detections", 1.0),
    "FN": ("missed_detections", 1.0),
    "SPL": ("spl", 100.0),
    "SoftSPL": ("soft_spl", 100.0),
    "DTG": ("distance_to_goal", 1.0),
}


#: Columns that also get their standard error over episodes (``SR_se``, ``SPL_se``).
STANDARD_ERRORS = ("SR", "SPL")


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
            se = float(values.std(ddof=1) / np.sqrt(len(values))) * scale if len(values) > 1 else float("nan")
            row[f"{column}_se"] = round(se, 2)
    return row
