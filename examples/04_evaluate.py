"""Evaluate a policy with several aggregation methods and write the paper-style table.

The Python API behind ``evaluate.py``: ``evaluate_methods`` plans one job per method (or one
shared rollout for the perception-independent expert), runs them here or on Ray, and
returns table rows and per-episode records.

    python examples/04_evaluate.py --episodes 10 --out runs/examples/results.json [--ray]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from objnav_env.evaluation import (
    PAPER_COLUMNS,
    EvaluationRequest,
    evaluate_methods,
    format_table,
    write_results,
)
from objnav_env.mapping.methods.configs import MethodConfig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="frontier", help="shortest_path, frontier or ppo")
    parser.add_argument("--perception", default="noisy")
    parser.add_argument("--methods", default="latest,averaging,weighted_averaging")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--max-steps", type=int, default=500)
    parser.add_argument("--ray", action="store_true", help="run the episode batches on a local Ray")
    parser.add_argument("--out", type=Path, default=Path("runs/examples/results.json"))
    args = parser.parse_args()

    specs = [MethodConfig.parse(key) for key in args.methods.split(",")]
    runner = None
    if args.ray:
        from objnav_env.evaluation.distributed import ray_runner

        runner = ray_runner(progress=False)
    request = EvaluationRequest(
        "ObjNav-v0",
        args.policy,
        args.perception,
        specs,
        "val",
        args.episodes,
        {"task": {"max_steps": args.max_steps}},
        batch_size=5 if args.ray else None,
    )
    rows, records = evaluate_methods(request, progress=False, runner=runner)
    print(format_table(rows, PAPER_COLUMNS))
    keyed = {
        f"{args.policy}/{row['perception']}/{row['method']}": records[row["method"]] for row in rows
    }
    write_results(args.out, rows, keyed)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
