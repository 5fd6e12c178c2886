"""The env in tianshou: a subprocess vector env and a ``Collector`` gathering episodes.

Any tianshou policy plugs in where the random one is (its networks must read the ``Dict``
observation). Needs ``pip install -e ".[integrations]"``.

    python examples/11_tianshou.py --envs 2 --episodes 4
"""

from __future__ import annotations

import argparse
from functools import partial

import gymnasium as gym
import numpy as np
from tianshou.algorithm.algorithm_base import RandomActionPolicy
from tianshou.data import Collector, VectorReplayBuffer
from tianshou.env import SubprocVectorEnv

import objnav_env  # noqa: F401


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument(
        "--small", action="store_true", help="32x24 camera, 10-step episodes (a smoke test)"
    )
    args = parser.parse_args()
    options = (
        {"width": 32, "height": 24, "task": {"max_steps": 10}, "max_episode_steps": 10}
        if args.small
        else {}
    )

    make = partial(gym.make, "objnav_env:ObjNav-v0", **options)
    envs = SubprocVectorEnv([make] * args.envs)
    envs.seed(list(range(args.envs)))
    policy = RandomActionPolicy(envs.action_space[0])
    collector = Collector(policy, envs, VectorReplayBuffer(10_000, args.envs))
    collector.reset()
    stats = collector.collect(n_episode=args.episodes)
    buffer = collector.buffer
    ends = buffer.sample_indices(0)[buffer.done[buffer.sample_indices(0)]]
    success = np.array([buffer.info[i]["is_success"] for i in ends])
    print(
        f"{stats.n_collected_episodes} episodes, {stats.n_collected_steps} steps; success rate {success.mean():.2f}"
    )
    envs.close()


if __name__ == "__main__":
    main()
