"""Swap perception models and aggregation methods: the same episodes, one run per pair.

Perception and method are plain ``gymnasium.make`` options chosen by registry name.
The shortest-path expert drives (it ignores the map), so only the found decision differs.

    python examples/02_perception_and_methods.py --episodes 3
"""

from __future__ import annotations

import argparse

import gymnasium as gym

from objnav_env.agents import POLICIES
from objnav_env.evaluation import run_episode
from objnav_env.mapping.methods import METHODS
from objnav_env.perception import PERCEPTIONS

PAIRS = [
    ("gt", "ground_truth"),
    ("noisy", "latest"),
    ("noisy", "averaging"),
    ("noisy", "weighted_averaging"),
    ("seg_rgbd", "latest"),
    ("seg_rgbd", "weighted_averaging"),
    ("detector", "skill_fusion"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=3, help="first N val episodes")
    parser.add_argument("--max-steps", type=int, default=300)
    args = parser.parse_args()
    print("perception models:", ", ".join(PERCEPTIONS.names()))
    print("methods:", ", ".join(METHODS.names()))
    for perception, method in PAIRS:
        env = gym.make(
            "objnav_env:ObjNav-v0",
            split="val",
            perception=perception,
            method=method,
            task={"max_steps": args.max_steps},
        )
        expert = POLICIES.build("shortest_path", env=env)
        records = [run_episode(env, expert, index) for index in range(args.episodes)]
        env.close()
        successes = int(sum(r["success"] for r in records))
        false_positives = int(sum(r["found_false_positive"] for r in records))
        print(
            f"{perception:>9} + {method:<19} success {successes}/{len(records)}, "
            f"false-positive decisions {false_positives}, "
            f"mean #FP objects on the map {sum(r['false_detections'] for r in records) / len(records):.1f}"
        )


if __name__ == "__main__":
    main()
