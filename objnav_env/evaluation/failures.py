"""Why episodes fail, from their records: a breakdown a README table can quote.

Every episode falls in exactly one class:

- ``success``;
- ``false_decision``: a wrong found decision (a look-alike accepted);
- ``no_decision_gave_up``: no decision, and the verifying planner gave up on at least one
  candidate (still refused after its step budget or its view points);
- ``no_decision_verifying``: no decision, the step limit came while verifying a candidate;
- ``no_decision_unseen``: no decision and no candidate verified (the target never showed
  up in the map as evidence before the step limit; for policies without a candidate log,
  every episode without a decision).

Example:
    python -m objnav_env.evaluation.failures results/rl/frontier_verify_seg_rgbd.json
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

#: The classes, in the order tables show them.
FAILURE_CLASSES = (
    "success",
    "false_decision",
    "no_decision_gave_up",
    "no_decision_verifying",
    "no_decision_unseen",
)


def failure_class(record: Mapping[str, Any]) -> str:
    """The class of one episode record (see the module docstring)."""
    if record["success"]:
        return "success"
    if record.get("found_false_positive"):
        return "false_decision"
    if record.get("gave_up_budget", 0) + record.get("gave_up_viewpoints", 0) > 0:
        return "no_decision_gave_up"
    if record.get("verifying_at_end", 0) > 0:
        return "no_decision_verifying"
    return "no_decision_unseen"


def failure_breakdown(records: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """Percent of episodes per class, plus ``episodes``."""
    classes = [failure_class(r) for r in records]
    if not classes:
        raise ValueError("no episode records")
    share = {name: round(100.0 * classes.count(name) / len(classes), 1) for name in FAILURE_CLASSES}
    return {"episodes": len(classes), **share}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description="Why episodes failed, per result row of evaluate.py --out files."
    )
    parser.add_argument("results", nargs="+", type=Path)
    args = parser.parse_args(argv)
    print("| result | " + " | ".join(("episodes",) + FAILURE_CLASSES) + " |")
    print("|---" * (len(FAILURE_CLASSES) + 2) + "|")
    for path in args.results:
        for key, records in json.loads(path.read_text())["episodes"].items():
            breakdown = failure_breakdown(records)
            print(
                f"| {path.stem}: {key} | "
                + " | ".join(str(breakdown[c]) for c in ("episodes",) + FAILURE_CLASSES)
                + " |"
            )


if __name__ == "__main__":
    main()
