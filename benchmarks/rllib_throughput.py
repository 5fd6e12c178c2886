"""RLlib PPO throughput with 1 and 2 env runners, measured in one run on a local Ray.

For each runner count: build the algorithm (``objnav_env.integrations.rllib.ppo_config``,
default env config: ego maps, 160x120 camera, ground truth), one warm-up iteration, then
``--iterations`` timed ones. Prints env steps/s of whole iterations (sampling + learning,
wall clock) and the 2-runner/1-runner ratio. On an N-core machine the runners share the cores
with the learner, which runs in the driver; on a cluster each runner has its own.

    python benchmarks/rllib_throughput.py --iterations 3 --batch 1000

``--quick``: one timed iteration of 64 env steps per runner count on 2 CPUs (a smoke test; the
same code paths, Ray's and RLlib's start-up included).
"""

from __future__ import annotations

import argparse
import json
import time

import ray

from objnav_env.integrations.rllib import DEFAULT_ENV_CONFIG, ppo_config

#: The options ``--quick`` sets.
QUICK = {"iterations": 1, "batch": 64, "cpus": 2}


def measure(runners: int, iterations: int, batch: int, renderer: str = "auto") -> dict[str, float]:
    """RLlib PPO with ``runners`` env runners: one warm-up iteration, then ``iterations`` timed.

    Args:
        runners: env runner actors.
        iterations: timed training iterations.
        batch: env steps per iteration (``train_batch_size``).
        renderer: the envs' renderer option.

    Returns:
        ``runners``, ``env_steps`` (timed), ``seconds`` (wall clock of the timed iterations) and
        ``steps_per_s`` (env steps per second).
    """
    config = {**DEFAULT_ENV_CONFIG, "renderer": renderer}
    algo = ppo_config(
        config, num_env_runners=runners, train_batch_size=batch, minibatch_size=min(256, batch)
    ).build_algo()
    before = algo.train()["env_runners"][
        "num_env_steps_sampled_lifetime"
    ]  # warm-up: actors, scenes, first update
    steps, seconds = 0, 0.0
    for _ in range(iterations):
        start = time.perf_counter()
        result = algo.train()
        seconds += time.perf_counter() - start
        total = result["env_runners"]["num_env_steps_sampled_lifetime"]
        steps, before = steps + int(total - before), total
    algo.stop()
    return {
        "runners": runners,
        "env_steps": steps,
        "seconds": seconds,
        "steps_per_s": steps / seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--batch", type=int, default=1000, help="env steps per iteration")
    parser.add_argument(
        "--cpus", type=int, default=None, help="CPUs of the local Ray (default: all)"
    )
    parser.add_argument(
        "--renderer", default="auto", help="the envs' renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a tiny run (a smoke test): "
        + ", ".join(f"--{key} {value}" for key, value in QUICK.items()),
    )
    args = parser.parse_args()
    if args.quick:
        for key, value in QUICK.items():
            setattr(args, key, value)
    ray.init(num_cpus=args.cpus, include_dashboard=False, log_to_driver=False)
    rows = [measure(runners, args.iterations, args.batch, args.renderer) for runners in (1, 2)]
    ray.shutdown()
    for row in rows:
        print(f"{row['runners']} env runner(s): {row['env_steps']} env steps in {row['seconds']:.1f} s, "
              f"{row['steps_per_s']:.1f} env steps/s")  # fmt: skip
    print(f"2 / 1 runners: x{rows[1]['steps_per_s'] / rows[0]['steps_per_s']:.2f}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
