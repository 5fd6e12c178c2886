"""Train PPO with RLlib, env runners as Ray actors: on this machine or on a cluster.

Without ``--address`` a local Ray starts. On a cluster: ``ray start --head`` on one node,
``ray start --address=HEAD:6379`` on the others (each with objnav_env installed), then run
this with ``--address auto`` on a node; ``--runners`` env runners spread over the nodes'
CPUs. Prints env steps per second per iteration. Needs ``pip install -e ".[rllib]"``.

    python examples/12_rllib.py --runners 2 --iterations 5
"""

from __future__ import annotations

import argparse
import time

import ray

from objnav_env.integrations.rllib import DEFAULT_ENV_CONFIG, ppo_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--address", help="a running Ray cluster (auto, HOST:PORT); default: start a local one"
    )
    parser.add_argument(
        "--runners", type=int, default=1, help="env runners (Ray actors stepping envs)"
    )
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--batch", type=int, default=1000, help="env steps per iteration")
    parser.add_argument(
        "--small", action="store_true", help="32x24 camera, 20-step episodes, 64-step batches"
    )
    args = parser.parse_args()
    env_config = dict(DEFAULT_ENV_CONFIG)
    batch, minibatch = args.batch, min(256, args.batch)
    if args.small:
        env_config.update(width=32, height=24, task={"max_steps": 20})
        batch, minibatch = 64, 32

    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    algo = ppo_config(
        env_config, num_env_runners=args.runners, train_batch_size=batch, minibatch_size=minibatch
    ).build_algo()
    sampled = 0
    for iteration in range(args.iterations):
        start = time.perf_counter()
        result = algo.train()
        seconds = time.perf_counter() - start
        total = int(result["env_runners"]["num_env_steps_sampled_lifetime"])
        returns = result["env_runners"].get("episode_return_mean", float("nan"))
        print(f"iteration {iteration}: {total - sampled} env steps in {seconds:.1f} s "
              f"({(total - sampled) / seconds:.1f} steps/s), mean return {returns:.2f}")  # fmt: skip
        sampled = total
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
