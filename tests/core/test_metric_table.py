"""One metric table yields the info keys, the results columns and the docs."""

from __future__ import annotations

from pathlib import Path

from objnav_env.core.metrics import (
    METRICS,
    STANDARD_ERRORS,
    SUMMARY_COLUMNS,
    TELEMETRY_KEYS,
    TEXT_KEYS,
    metrics_markdown,
    summarize,
)
from objnav_env.envs.info import METRIC_KEYS, NUMERIC_KEYS, STRING_KEYS

DOCS = Path(__file__).resolve().parents[2] / "docs" / "evaluation.md"


def test_info_keys_and_columns_come_from_the_table():
    assert METRIC_KEYS == tuple(m.key for m in METRICS if not m.text)
    assert all(key in NUMERIC_KEYS for key in METRIC_KEYS)
    assert set(TEXT_KEYS) <= set(STRING_KEYS) and "accepted_category" in TEXT_KEYS
    assert list(SUMMARY_COLUMNS) == [m.column for m in METRICS if m.column]
    # The telemetry is in records and info only: no table column.
    assert TELEMETRY_KEYS and not any(m.column for m in METRICS if m.telemetry)
    numeric = [m for m in METRICS if not m.text]
    row = summarize([{m.key: 1.0 for m in numeric}, {m.key: 0.0 for m in numeric}])
    assert {f"{c}_se" for c in STANDARD_ERRORS} <= set(row) and row["SR"] == 50.0


def test_the_docs_show_the_current_table():
    assert metrics_markdown() in DOCS.read_text(), (
        "docs/evaluation.md's metric table is stale: paste metrics_markdown()"
    )
