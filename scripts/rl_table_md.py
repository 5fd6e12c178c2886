"""The RL table of docs/findings.md from evaluate.py result files: every row with its standard error,
the share of its own ground-truth-to-latest gap a method closes, and the paper's PPO row.

usage: python scripts/rl_table_md.py results/rl/*.json [--model emsanet] [--figure docs/rl_methods.png]

The paper's row is its PPO agent with each perception model's counterpart (EMSANet for the RGB-D
models, SegFormer for RGB, Mask R-CNN for the detector; ``--model`` fixes one for every row).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from objnav_env.evaluation.paper import COUNTERPARTS, paper_key, paper_rows

#: Agents whose ground-truth and latest rows are another's: the verifying explorers act exactly
#: like the plain one when there are no candidates (ground truth, latest; a test checks it for
#: ``frontier_verify``, and ``frontier_found`` with an accept-all model is ``frontier_verify``).
SAME_ANCHORS = {"frontier_verify": ("frontier", ""), "frontier_found": ("frontier", "")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="+", type=Path)
    parser.add_argument(
        "--model",
        help="the paper's model beside every row (default: each perception model's counterpart)",
    )
    parser.add_argument(
        "--paper", type=Path, help="the paper's results (default: the shipped paper_results.json)"
    )
    parser.add_argument(
        "--figure",
        type=Path,
        help="also draw every method's SR per policy (with the paper's PPO SR as markers) to this PNG",
    )
    parser.add_argument(
        "--perception",
        default="seg_rgbd",
        help="the perception model of --figure (default seg_rgbd)",
    )
    args = parser.parse_args()
    # Imported here: objnav_env.evaluation loads the env stack (seconds); --help needs none of it.
    from objnav_env.evaluation.paper import load_paper_results

    rows = [row for path in args.results for row in json.loads(path.read_text())["rows"]]
    paper = load_paper_results(args.paper)
    if args.figure:
        draw_figure(rows, args.figure, args.perception, paper, args.model)
    agent = lambda r: (r["policy"], r.get("checkpoint", ""))  # noqa: E731
    # The ground-truth row is one per agent (no perception); `latest` is per perception model.
    gts = {agent(r): r["SR"] for r in rows if r["method"] == "ground_truth"}
    latests = {(agent(r), r["perception"]): r["SR"] for r in rows if r["method"] == "latest"}
    print(
        "| policy | tuning | perception | method | episodes | SR ± SE | FPR | FNR | #FP | #FN | SPL | gap closed | paper PPO SR / FPR / FNR (model) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    theirs: dict[str, dict] = {}  # the paper's rows per model, read once
    for r in rows:
        name = {
            "ppo": r.get("checkpoint") or "ppo",
            "ppo_found": f"{r.get('checkpoint')} + learned found",
        }.get(r["policy"], r["policy"])
        # ppo_found's motion is its checkpoint's: its gap is measured on that checkpoint's rows.
        anchor = (
            ("ppo", r.get("checkpoint", ""))
            if r["policy"] == "ppo_found"
            else SAME_ANCHORS.get(r["policy"], agent(r))
        )
        gt, latest = gts.get(anchor), latests.get((anchor, r["perception"]))
        closed = ""
        if (
            r["method"] not in ("ground_truth", "latest")
            and gt is not None
            and latest is not None
            and gt > latest
        ):
            closed = f"{(r['SR'] - latest) / (gt - latest):.2f}"
        model = args.model or COUNTERPARTS.get(r["perception"], "emsanet")
        if paper and model not in theirs:
            theirs[model] = paper_rows(paper, "rl_policy", model)
        p = theirs.get(model, {}).get(paper_key(r))
        reference = f"{p['SR']:.1f} / {p['FPR']:.1f} / {p['FNR']:.1f} ({model})" if p else "–"
        tuning = r.get("tuning", "shortest_path")
        if r.get("params_from", tuning) not in ("", tuning):  # a method the profile has no row for
            tuning += f" ({r['params_from']} values)"
        print(
            f"| {name} | {tuning} | {r['perception']} | `{r['method']}` | {r['episodes']} | {r['SR']:.1f} ± {r.get('SR_se', float('nan')):.1f} "
            f"| {r['FPR']:.1f} | {r['FNR']:.1f} | {r['FP']:.2f} | {r['FN']:.2f} | {r['SPL']:.1f} | {closed} | {reference} |"
        )


def draw_figure(
    rows: list[dict], path: Path, perception: str, paper: dict | None, model: str | None
) -> None:
    from objnav_env.evaluation.plots import plot_method_bars

    model = model or COUNTERPARTS.get(perception, "emsanet")
    reference: dict[str, float] = {}
    if paper:
        theirs = paper_rows(paper, "rl_policy", model)
        for r in rows:
            if (p := theirs.get(paper_key(r))) is not None:
                reference[r["method"]] = p["SR"]
    plot_method_bars(
        rows, path, perception, reference=reference, reference_label=f"paper PPO ({model})"
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
