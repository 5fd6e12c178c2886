"""What the verifying explorer's candidates were: the object nearest to each candidate's centre
(the real target or which look-alike) and how its verification ended, per episode.

Reads the scene's ground truth, so it is an analysis tool, not something a policy may use.

usage: python studies/candidate_diagnostic.py --perception seg_rgbd --episodes 20 [--tuning search]
"""

from __future__ import annotations

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

from objnav_env.agents import POLICIES
from objnav_env.evaluation.rollout import rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--perception", default="seg_rgbd")
    parser.add_argument("--method", default="weighted_averaging")
    parser.add_argument("--tuning", default="search")
    parser.add_argument("--episodes", type=int, default=20, help="first N val episodes")
    parser.add_argument("--max-steps", type=int, default=500)
    args = parser.parse_args()
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception=args.perception,
        method=args.method,
        tuning=args.tuning,
        task={"max_steps": args.max_steps},
    )
    policy = POLICIES.build("frontier_verify", env=env)
    base = env.unwrapped
    tally: Counter = Counter()
    for index in range(args.episodes):
        for step in rollout(env, policy, index):  # noqa: B007 - the last step is read below
            pass
        metrics, target = step.info["metrics"], base.task.episode.target
        parts = []
        for record in policy.planner.log:
            nearest = min(
                base.assets.scene.objects,
                key=lambda o: np.hypot(
                    o.position[0] - record.centre[0], o.position[1] - record.centre[1]
                ),
            )
            real = nearest.category == target
            outcome = record.outcome or "open"
            parts.append(
                f"{outcome}:{'REAL' if real else nearest.category}:{record.steps}/{record.viewpoints}"
            )
            tally[(outcome, "real" if real else "look-alike")] += 1
        print(
            f"episode {index} {target}: success {metrics['success']:.0f}, false decision {metrics['found_false_positive']:.0f} | {' '.join(parts)}"
        )
    print("outcome × candidate:", dict(sorted(tally.items())))
    env.close()


if __name__ == "__main__":
    main()
