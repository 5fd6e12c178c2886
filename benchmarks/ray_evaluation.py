"""Distributed evaluation on a local Ray against the plain run: wall time and equality.

Runs the same (methods × episodes) grid both ways in one process and prints both times, the
speed-up and whether the records are identical. On an N-core machine the speed-up is bounded
by N (and by the slowest batch); on a cluster by its cores.

    python benchmarks/ray_evaluation.py --policy frontier --perception noisy --episodes 12 --cpus 2

``--quick``: one method, 2 episodes of 10 steps in 2 Ray tasks on 2 CPUs (a smoke test; the
same code paths, Ray's start-up included).
"""

from __future__ import annotations

import argparse
import json
import time

from objnav_env.evaluation import EvaluationRequest, evaluate_methods
from objnav_env.evaluation.distributed import init_ray, ray_runner
from objnav_env.mapping.methods.configs import MethodConfig

#: The options ``--quick`` sets.
QUICK = {"methods": "latest", "episodes": 2, "max_steps": 10, "batch_size": 1, "cpus": 2}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="frontier")
    parser.add_argument("--perception", default="noisy")
    parser.add_argument("--methods", default="latest,averaging")
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--max-steps", type=int, default=300)
    parser.add_argument("--batch-size", type=int, default=3)
    parser.add_argument(
        "--cpus", type=int, default=None, help="CPUs of the local Ray (default: all)"
    )
    parser.add_argument(
        "--renderer", default="auto", help="the envs' renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a tiny grid (a smoke test): "
        + ", ".join(f"--{key.replace('_', '-')} {value}" for key, value in QUICK.items()),
    )
    args = parser.parse_args()
    if args.quick:
        for key, value in QUICK.items():
            setattr(args, key, value)
    specs = [MethodConfig.parse(key) for key in args.methods.split(",")]
    options = {"task": {"max_steps": args.max_steps}, "renderer": args.renderer}
    common = ("ObjNav-v0", args.policy, args.perception, specs, "val", args.episodes, options)

    started = time.perf_counter()
    plain_rows, plain = evaluate_methods(EvaluationRequest(*common), progress=False)
    plain_seconds = time.perf_counter() - started

    init_ray(num_cpus=args.cpus)  # started outside the timing: a cluster is up before a run
    started = time.perf_counter()
    ray_rows, distributed = evaluate_methods(
        EvaluationRequest(*common, batch_size=args.batch_size),
        progress=False,
        runner=ray_runner(progress=False),
    )
    ray_seconds = time.perf_counter() - started

    same = json.dumps([plain_rows, plain]) == json.dumps([ray_rows, distributed])
    jobs = len(specs) * -(-args.episodes // args.batch_size)
    print(
        f"{args.policy} / {args.perception} / {len(specs)} methods x {args.episodes} episodes, {jobs} Ray tasks"
    )
    print(f"plain run      {plain_seconds:7.1f} s")
    print(f"local Ray      {ray_seconds:7.1f} s   (speed-up {plain_seconds / ray_seconds:.2f}x)")
    print(f"identical results: {same}")


if __name__ == "__main__":
    main()
