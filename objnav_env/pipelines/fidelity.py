"""Which of the paper's findings a results table reproduces (Kendall τ, orderings, gap closed, effects).

Examples:
    python -m objnav_env.pipelines.fidelity docs/results/shortest_path_seg_rgbd.json --paper emsanet
    python -m objnav_env.pipelines.fidelity docs/results/rl/ppo_gt_seg_rgbd*.json    # rows merged
    python -m objnav_env.pipelines.fidelity docs/results/shortest_path_*.json docs/results/rl/ppo_gt_*.json \\
        --markdown docs/results/fidelity.md
    python -m objnav_env.pipelines.fidelity docs/results/shortest_path_seg_rgbd_fov58*.json \\
        --stand-in stubborn=stubborn_released    # Stubborn as the released code fits it

Rows of every file are grouped by policy, checkpoint, protocol, tuning and perception model
(the ground-truth rows join every group of theirs); each group with at least two of the
paper's methods is compared with the
paper's table of the same policy ("shortest_path" for the expert, "rl_policy" otherwise) and
the counterpart of its perception model, or ``--paper``. The findings are defined in
:mod:`objnav_env.evaluation.findings`.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from objnav_env.evaluation.findings import Fidelity, fidelity, fidelity_markdown
from objnav_env.evaluation.paper import COUNTERPARTS, load_paper_results
from objnav_env.pipelines._parser import CommandParser

GroupKey = tuple[str, str, str, str, str]


def groups(files: list[Path]) -> dict[GroupKey, list[dict[str, Any]]]:
    """(policy, checkpoint, protocol, tuning, perception) → rows; the ground-truth rows join
    every group of their policy, checkpoint, protocol and tuning."""
    by_group: dict[GroupKey, list[dict[str, Any]]] = defaultdict(list)
    truth: dict[tuple[str, ...], list[dict[str, Any]]] = defaultdict(list)
    for path in files:
        try:
            rows = json.loads(path.read_text())["rows"]
        except (OSError, ValueError, KeyError) as error:
            raise ValueError(f"{path}: not an evaluate.py results file ({error})") from None
        for row in rows:
            run = (
                row["policy"],
                row.get("checkpoint", ""),
                row.get("protocol", ""),
                row.get("tuning", ""),
            )
            if row["perception"] == "gt":
                truth[run].append(row)
            else:
                by_group[(*run, row["perception"])].append(row)
    for key, rows in by_group.items():
        known = {r["method"] for r in rows}
        rows.extend(r for r in truth[key[:4]] if r["method"] not in known)
    return dict(by_group)


def compare(
    files: list[Path],
    model: str | None,
    paper_file: Path | None,
    min_gap: float,
    stand_ins: dict[str, str] | None = None,
) -> list[tuple[str, Fidelity]]:
    """The findings of every group of rows in ``files``, labelled by policy/checkpoint
    (``stand_ins``: see :func:`~objnav_env.evaluation.findings.fidelity`)."""
    paper = load_paper_results(paper_file)
    results = []
    for (policy, checkpoint, protocol, tuning, perception), rows in sorted(groups(files).items()):
        table = "shortest_path" if policy == "shortest_path" else "rl_policy"
        counterpart = model or COUNTERPARTS.get(perception)
        if counterpart is None:
            raise ValueError(f"no paper counterpart for perception {perception!r}: pass --paper")
        found = fidelity(rows, paper, table, counterpart, min_gap, stand_ins)
        if len(found.methods) < 2:
            continue  # nothing to compare (e.g. a learned found decision's single row)
        details = [
            d
            for d in (
                checkpoint,
                f"{protocol} protocol" if policy == "shortest_path" else "",
                f"{tuning} tuning" if tuning == "search" else "",
            )
            if d
        ]
        results.append((policy + (f" ({', '.join(details)})" if details else ""), found))
    return results


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="+", type=Path, help="evaluate.py --out JSON files")
    parser.add_argument(
        "--paper",
        choices=("emsanet", "segformer", "maskrcnn"),
        help="the paper's model to compare with (default: each perception model's counterpart)",
    )
    parser.add_argument(
        "--paper-file",
        type=Path,
        help="the paper's results (default: the shipped objnav_env/evaluation/paper_results.json)",
    )
    parser.add_argument(
        "--min-gap", type=float, default=5.0, help="SR points that make an ordering clear (5)"
    )
    parser.add_argument(
        "--stand-in",
        action="append",
        default=[],
        metavar="PAPER=OURS",
        help="compare the paper's rows of method PAPER with our rows of method OURS "
        "instead of ours of the same name (e.g. stubborn=stubborn_released; repeatable)",
    )
    parser.add_argument("--json", type=Path, help="also write the findings as JSON here")
    parser.add_argument("--markdown", type=Path, help="also write the markdown table here")
    args = parser.parse_args(argv)
    missing = [str(p) for p in args.results if not p.is_file()]
    if missing:
        parser.error(f"no such results file: {', '.join(missing)}")
    stand_ins = {}
    for spec in args.stand_in:
        paper_name, equals, ours = spec.partition("=")
        if not (paper_name and equals and ours):
            parser.error(f"--stand-in needs PAPER=OURS (method names), got {spec!r}")
        stand_ins[paper_name] = ours
    try:
        results = compare(args.results, args.paper, args.paper_file, args.min_gap, stand_ins)
    except ValueError as error:
        parser.error(str(error))
    table = fidelity_markdown(results)
    print(table)
    if args.json:
        args.json.write_text(
            json.dumps([{"label": label, **f.to_dict()} for label, f in results], indent=1) + "\n"
        )
    if args.markdown:
        sources = " ".join(
            [str(p) for p in args.results] + [f"--stand-in {spec}" for spec in args.stand_in]
        )
        command = f"python -m objnav_env.pipelines.fidelity {sources} --markdown {args.markdown}"
        args.markdown.write_text(f"<!-- written by: {command} -->\n\n{table}\n")
    if not results:
        print("no rows to compare", file=sys.stderr)


if __name__ == "__main__":
    main()
