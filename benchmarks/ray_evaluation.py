"""Distributed evaluation on a local Ray against the plain run: wall time and equality.

Runs the same (methods × episodes) grid both ways in one process and prints both times, the
speed-up and whether the records are identical. On an N-core machine the speed-up is bounded
by N (and by the slowest batch); on a cluster by its cores.

    python benchmarks/ray_evaluation.py --policy frontier --perception noisy --episodes 12 --cpus 2
"""

from __future__ import annotations

import argparse
import json
import time

from objnav_env.evaluation import evaluate_methods
from objnav_env.evaluation.distributed import init_ray, ray_runner
from objnav_env.mapping.aggregators.methods import MethodSpec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="frontier")
    parser.add_argument("--perception", default="noisy")
    parser.add_argument("--methods", default="latest,averaging")
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--max-steps", type=int, default=300)
    parser.add_argument("--batch-size", type=int, default=3)
    parser.add_argument("--cpus", type=int, default=None, help="CPUs of the local Ray (default: all)")
    args = parser.parse_args()
    specs = [MethodSpec.parse(key) for key in args.methods.split(",")]
    common = ("ObjNav-v0", args.policy, args.perception, specs, "val", args.episodes, {"task": {"max_steps": args.max_steps}})

    started = time.perf_counter()
    plain_rows, plain = evaluate_methods(*common, progress=False)
    plain_seconds = time.perf_counter() - started

    init_ray(num_cpus=args.cpus)  # started outside the timing: a cluster is up before a run
    started = time.perf_counter()
    ray_rows, distributed = evaluate_methods(*common, progress=False, runner=ray_runner(progress=False),
                                             batch_size=args.batch_size)
    ray_seconds = time.perf_counter() - started

    same = json.dumps([plain_rows, plain]) == json.dumps([ray_rows, distributed])
    jobs = len(specs) * -(-args.episodes // args.batch_size)
    print(f"{args.policy} / {args.perception} / {len(specs)} methods x {args.episodes} episodes, {jobs} Ray tasks")
    print(f"plain run      {plain_seconds:7.1f} s")
    print(f"local Ray      {ray_seconds:7.1f} s   (speed-up {plain_seconds / ray_seconds:.2f}x)")
    print(f"identical results: {same}")


if __name__ == "__main__":
    main()
