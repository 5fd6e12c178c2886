"""Why episodes failed: the failure breakdown of evaluate.py results, per row, as a table and a figure.

Examples:
    objnav-failures docs/results/shortest_path_seg_rgbd.json docs/results/rl/ppo_scratch_seg_rgbd.json
    python -m objnav_env.pipelines.failures results/*.json --confusion
    python -m objnav_env.pipelines.failures docs/results/shortest_path_seg_rgbd.json \\
        --select ground_truth,latest,weighted_averaging --figure docs/failures.png

Every episode record falls in one class of
:data:`~objnav_env.evaluation.failures.FAILURE_CLASSES` (percent of the row's episodes); the
table also gives the mean views of the accepted object before correct and false decisions.
``--exposure-figure`` draws how often each row's map held a look-alike its found rule
accepted, and how often the episode then ended on it; ``--order`` splits those episodes by
whether the look-alike came before the goal's first view. ``--confusion`` adds, per row, the
categories false decisions accepted against the target.
``--candidate-log`` prints the verifying planners' candidate-log classes instead (they need
no telemetry). Records written before the telemetry existed have no failure classes: re-run
the evaluation.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from objnav_env.evaluation.failures import (
    breakdown_markdown,
    candidate_markdown,
    confusion_markdown,
    failure_breakdown,
    has_telemetry,
    order_markdown,
)
from objnav_env.perception import PERCEPTIONS
from objnav_env.pipelines._parser import CommandParser


def load_rows(
    paths: list[Path], select: list[str] | None = None
) -> dict[str, list[dict[str, Any]]]:
    """``{"<file stem>: <policy>/<perception>/<method>": records}`` of results files, in file
    and row order; with ``select``, only the rows whose method is one of those names.

    Raises:
        ValueError: a file is missing or not a results file (the message names it).
    """
    rows: dict[str, list[dict[str, Any]]] = {}
    for path in paths:
        try:
            content = json.loads(path.read_text())
            episodes = content["episodes"]
        except FileNotFoundError:
            raise ValueError(f"{path}: no such file") from None
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ValueError(
                f"{path}: not an evaluate.py results file ({type(error).__name__}: {error})"
            ) from None
        for key, records in episodes.items():
            method = key.split("/", 2)[-1]
            if select is None or method in select:
                rows[f"{path.stem}: {key}"] = records
    return rows


def figure_label(label: str) -> str:
    """A short bar label: who drove (the expert, or the file name before its perception
    model, e.g. ``ppo_scratch``), then perception and method."""
    stem, key = label.split(": ", 1)
    policy, perception, method = key.split("/", 2)
    who = stem
    for name in sorted(PERCEPTIONS.names(), key=len, reverse=True):
        if f"_{name}" in stem:
            who = stem.split(f"_{name}")[0]
            break
    if policy == "shortest_path":
        who = "expert"
    return f"{who}\n{perception}\n{method.replace('weighted_averaging', 'weighted avg.')}"


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description="Why episodes failed, per row of evaluate.py --out files.")
    parser.add_argument("results", nargs="+", type=Path, help="evaluate.py --out JSON files")
    parser.add_argument(
        "--select", help="comma-separated method names: only these rows (e.g. latest,averaging)"
    )
    parser.add_argument(
        "--confusion",
        action="store_true",
        help="also the accepted category against the target of each row's false decisions",
    )
    parser.add_argument(
        "--order",
        action="store_true",
        help="also the exposed episodes split by what came first: an accepted look-alike "
        "before the goal was ever in view, or the goal's first view (and how often each was taken)",
    )
    parser.add_argument(
        "--candidate-log",
        action="store_true",
        help="the verifying planners' candidate-log classes instead (gave up, verifying, ...)",
    )
    parser.add_argument("--figure", type=Path, help="write the stacked-bar figure here (PNG)")
    parser.add_argument(
        "--exposure-figure",
        type=Path,
        help="write the exposure figure here (PNG): per row, how often the map held an "
        "accepted look-alike and how often the episode then ended on it",
    )
    parser.add_argument("--title", default="", help="the figures' title")
    parser.add_argument("--json", type=Path, help="write the breakdowns here as JSON")
    args = parser.parse_args(argv)
    select = [name.strip() for name in args.select.split(",")] if args.select else None
    try:
        rows = load_rows(args.results, select)
    except ValueError as error:
        parser.error(str(error))
    if not rows:
        parser.error("no rows selected" + (f" (--select {args.select})" if select else ""))
    if args.candidate_log:
        print(candidate_markdown(rows))
        return
    print(breakdown_markdown(rows))
    without = [label for label, records in rows.items() if not all(map(has_telemetry, records))]
    if without:
        print(
            f"\n{len(without)} row(s) have records without telemetry (written before it existed); "
            "re-run their evaluation to classify them: " + ", ".join(without),
            file=sys.stderr,
        )
    classified = {label: records for label, records in rows.items() if label not in without}
    if args.order and classified:
        print("\nExposed episodes by what came first (% of episodes; taken: % of those)\n")
        print(order_markdown(classified))
    if args.confusion:
        for label, records in classified.items():
            print(f"\nFalse decisions of {label}: accepted category (columns) by target (rows)\n")
            print(confusion_markdown(records))
    breakdowns = {label: failure_breakdown(records) for label, records in classified.items()}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(breakdowns, indent=1) + "\n")
        print(f"wrote {args.json}")
    figures = [(args.figure, "plot_failures"), (args.exposure_figure, "plot_exposure")]
    if any(path for path, _ in figures):
        from objnav_env.evaluation import plots

        if not breakdowns:
            parser.error("no row with telemetry to draw")
        labelled = {figure_label(label): b for label, b in breakdowns.items()}
        for path, draw in figures:
            if path:
                getattr(plots, draw)(labelled, path, args.title)
                print(f"wrote {path}")


if __name__ == "__main__":
    main()
