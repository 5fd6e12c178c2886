"""The env with Gymnasium's own tools: vector envs, statistics, time limits, videos.

python examples/06_gymnasium_tools.py --envs 2 --steps 30 --videos runs/examples/videos
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import objnav_env  # noqa: F401


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--videos", type=Path, default=Path("runs/examples/videos"))
    args = parser.parse_args()

    # One process per env, batched observations; RecordEpisodeStatistics adds info["episode"].
    vec = gym.make_vec(
        "objnav_env:ObjNav-v0",
        num_envs=args.envs,
        vectorization_mode="async",
        wrappers=[gym.wrappers.RecordEpisodeStatistics],
        split="val",
        max_episode_steps=10,
    )
    observations, _ = vec.reset(seed=0)
    print("batched rgb:", observations["rgb"].shape)
    for _ in range(args.steps):
        observations, _, terminated, truncated, infos = vec.step(vec.action_space.sample())
        if "episode" in infos:
            ended = infos["_episode"]
            print(
                "episodes ended: lengths",
                infos["episode"]["l"][ended],
                "returns",
                np.round(infos["episode"]["r"][ended], 2),
            )
    vec.close()

    # TimeLimit (max_episode_steps) and RecordVideo (needs moviepy) on one env.
    env = gym.make(
        "objnav_env:ObjNav-v0", split="val", render_mode="rgb_array", max_episode_steps=8
    )
    env = gym.wrappers.RecordVideo(
        env, str(args.videos), episode_trigger=lambda episode: episode < 2
    )
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
    env.close()
    print("videos:", sorted(p.name for p in args.videos.glob("*.mp4")))


if __name__ == "__main__":
    main()
