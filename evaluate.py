"""Evaluate a policy on ObjNav episodes and print the paper's metrics.

Example:
    python evaluate.py --policy shortest_path --perception gt --split val --episodes 50 --out results.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym

import objnav_env
from agents import POLICIES
from objnav_env.evaluation import evaluate, format_table, write_results


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Evaluate a policy on ObjNav episodes.")
    parser.add_argument("--env-id", default="ObjNav-v0", choices=objnav_env.ENV_IDS, help="registered env ID")
    parser.add_argument("--policy", default="shortest_path", help=f"one of {', '.join(POLICIES.names())}")
    parser.add_argument("--perception", default="gt", help="perception model name (default gt)")
    parser.add_argument("--aggregator", default="ground_truth", help="aggregation method (default ground_truth)")
    parser.add_argument("--split", default="val", choices=("train", "val", "test"))
    parser.add_argument("--episodes", type=int, default=50, help="first N episodes of the split")
    parser.add_argument("--out", type=Path, help="write results JSON here")
    parser.add_argument("--video", type=Path, metavar="DIR", help="write mp4 videos of the first episodes here")
    parser.add_argument("--video-episodes", type=int, default=3, help="how many episodes to film (default 3)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    args = parser.parse_args(argv)
    POLICIES.get(args.policy)  # fail fast on an unknown name
    env = gym.make(
        f"objnav_env:{args.env_id}",
        split=args.split,
        perception=args.perception,
        aggregator=args.aggregator,
        render_mode="rgb_array" if args.video else None,
    )
    policy = POLICIES.build(args.policy, env=env)
    labels = {"policy": args.policy, "perception": args.perception, "aggregator": args.aggregator}
    row, records = evaluate(env, policy, args.episodes, labels, args.video, args.video_episodes, not args.no_progress)
    env.close()
    print(format_table([row]))
    if args.out:
        write_results(args.out, [row], {f"{args.policy}/{args.perception}/{args.aggregator}": records})
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
