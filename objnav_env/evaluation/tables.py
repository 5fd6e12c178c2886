"""Result tables: the identifying columns of a row, the printed table, JSON + CSV files."""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from objnav_env.core.metrics import SUMMARY_COLUMNS
from objnav_env.mapping.methods.configs import MethodConfig

#: Columns of the printed results table, in order: a row's identity, then every metric column
#: of :data:`~objnav_env.core.metrics.METRICS`.
TABLE_COLUMNS = ("policy", "perception", "method", "episodes", *SUMMARY_COLUMNS)

#: The paper's table layout (method, ablation switches, metrics).
PAPER_COLUMNS = (
    "policy",
    "checkpoint",
    "method",
    "perception",
    "calibrated",
    "uncertainty_found",
    "protocol",
    "episodes",
    "SR",
    "SR_se",
    "FPR",
    "FNR",
    "FP",
    "FN",
    "SPL",
)


def row_labels(
    policy: str,
    perception: str,
    spec: MethodConfig,
    protocol: str = "until_found",
    checkpoint: str = "",
    tuning: str = "shortest_path",
    params_from: str | None = None,
) -> dict[str, Any]:
    """The identifying columns of a result row for one method configuration scored by
    ``protocol`` (rows of different protocols, checkpoints or tunings never mix).

    Args:
        checkpoint: the learned policy's checkpoint ("" for policies without one).
        tuning: the method's tuned-parameter profile asked for.
        params_from: the profile the method's parameters came from (``tuning``, or
            ``"shortest_path"`` for a method ``tuning`` has no row for; ``""`` for a method
            without tuned parameters); defaults to ``tuning``.
    """
    return {
        "policy": policy,
        "perception": perception,
        "method": spec.key,
        "calibrated": spec.calibrated,
        "uncertainty_found": bool(spec.uncertainty_found),
        "weighting": spec.weighting,
        "checkpoint": checkpoint,
        "protocol": protocol,
        "tuning": tuning,
        "params_from": tuning if params_from is None else params_from,
    }


#: What ``format_table`` prints in the ``calibrated`` column of a method that reads labels.
NOT_APPLICABLE = "–"


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[str] = TABLE_COLUMNS) -> str:
    """A plain-text table of result rows. A method that reads labels, not probabilities, has
    no calibration to switch: its ``calibrated`` cell reads :data:`NOT_APPLICABLE`, and a line
    under the table says so."""
    cells = [[_cell(row, c) for c in columns] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(columns, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths)) for r in cells]
    if "calibrated" in columns and any(
        r[columns.index("calibrated")] == NOT_APPLICABLE for r in cells
    ):
        lines.append(
            f"calibrated {NOT_APPLICABLE}: the method reads labels (or ground truth), not "
            "probabilities, so there is no temperature to apply"
        )
    return "\n".join(lines)


def _cell(row: dict[str, Any], column: str) -> str:
    if column == "calibrated" and _reads_labels(row.get("method")):
        return NOT_APPLICABLE
    return _format(row.get(column, ""))


def _reads_labels(key: Any) -> bool:
    """Whether the method of result key ``key`` reads no probabilities (False if unknown)."""
    if not isinstance(key, str):
        return False
    try:
        spec = MethodConfig.parse(key)
    except (ValueError, KeyError):
        return False
    return not spec.uses_probabilities


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.2f}"
    return "" if value is None else str(value)


def write_results(
    path: Path,
    rows: Sequence[dict[str, Any]],
    records: dict[str, list[dict[str, Any]]],
    settings: dict[str, Any] | None = None,
    command: str | None = None,
) -> Path:
    """Write ``{"rows": [...], "episodes": {...}, "settings": {...}}`` JSON (rates in percent)
    and the rows as a CSV beside it (same name, ``.csv``); returns the CSV path. Each file is
    written to a temporary name and renamed, so a kill never leaves half a file.

    Args:
        path: the JSON file.
        rows: table rows.
        records: ``{"policy/perception/method": [episode record, ...]}``.
        settings: what else the rows depend on (env ID, split, step limit, ...), checked when
            a later run extends the file (``evaluate.py --resume``).
        command: the command line that wrote the file.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    content: dict[str, Any] = {"rows": list(rows), "episodes": records}
    if settings is not None:
        content["settings"] = settings
    if command is not None:
        content["command"] = command
    csv_path = path.with_suffix(".csv")
    columns = list(dict.fromkeys(key for row in rows for key in row))
    partial_csv = csv_path.with_name(f".{csv_path.name}.partial")
    with partial_csv.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, columns)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(partial_csv, csv_path)
    partial_json = path.with_name(f".{path.name}.partial")
    partial_json.write_text(json.dumps(content, indent=1))
    os.replace(partial_json, path)  # last: a complete JSON means a complete run
    return csv_path


def read_records(
    path: Path,
) -> tuple[dict[str, list[dict[str, Any]]], list[dict[str, Any]], dict[str, Any] | None]:
    """A results JSON of :func:`write_results` as (``{method key: records}``, rows, settings
    or None for files written before settings were recorded)."""
    content = json.loads(Path(path).read_text())
    records = {key.split("/", 2)[2]: value for key, value in content["episodes"].items()}
    return records, content["rows"], content.get("settings")
