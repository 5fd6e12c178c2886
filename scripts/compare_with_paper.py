"""Print a markdown table of our results beside the paper's.

Example:
    python scripts/compare_with_paper.py results/shortest_path_seg_rgbd.json --model emsanet

The paper's numbers ship with the package (:mod:`objnav_env.evaluation.paper`); ``--paper``
reads another file in the same format.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from objnav_env.evaluation.paper import COUNTERPARTS, paper_key, paper_rows


def flag(value: bool) -> str:
    """A table cell for a yes/no setting."""
    return "✓" if value else "✗"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="evaluate.py --out JSON")
    parser.add_argument(
        "--paper", type=Path, help="the paper's results (default: the shipped paper_results.json)"
    )
    parser.add_argument(
        "--model", help="paper model (default: the counterpart of our perception model)"
    )
    parser.add_argument("--table", default="shortest_path", choices=("shortest_path", "rl_policy"))
    args = parser.parse_args()
    from objnav_env.evaluation.paper import load_paper_results

    rows = json.loads(args.results.read_text())["rows"]
    ours = next(r["perception"] for r in rows if r["perception"] != "gt")
    model = args.model or COUNTERPARTS.get(ours)
    theirs = paper_rows(load_paper_results(args.paper), args.table, model)
    metrics = ("SR", "FPR", "FNR", "FP", "FN", "SPL")
    print(
        f"| method | cal. | unc. found | {' | '.join(metrics)} | paper ({model}) SR | FPR | FNR | #FP | #FN |"
    )
    print("|---|---|---|" + "---|" * (len(metrics) + 5))
    for row in rows:
        mine = " | ".join(
            f"{row[m]:.1f}" if m not in ("FP", "FN") else f"{row[m]:.2f}" for m in metrics
        )
        reference = theirs.get(paper_key(row))
        if reference:
            paper_cells = " | ".join(
                f"{reference[m]:.1f}" if m not in ("FP", "FN") else f"{reference[m]:.2f}"
                for m in ("SR", "FPR", "FNR", "FP", "FN")
            )
        else:
            paper_cells = " | ".join(["–"] * 5)
        print(
            f"| `{row['method']}` | {flag(row['calibrated'])} | {flag(row['uncertainty_found'])} | {mine} | {paper_cells} |"
        )


if __name__ == "__main__":
    main()
