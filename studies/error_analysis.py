"""How systematic are a perception model's false target detections in the map?

A real network trained on other data makes *per-instance* errors: it takes an unseen sofa
for a bed in every view. Noise makes one-frame errors. Counting methods (hits/views, skill
fusion) reject the second kind and accept the first, so the split decides which methods
work. This command drives the shortest-path expert through val episodes with a perception
model and, for every frame, finds the object instances (by their ground-truth ids) whose
projected map cells the model labels as the episode's target although they are no goal
instance. An instance so labelled in at least ``--views`` frames of one episode is a
*systematic* error; the report gives the share of false-target frames (and of falsely
labelled instances) that are systematic against the share that are one-frame noise.

Example:
    python -m studies.error_analysis --perception seg_rgbd --episodes 60
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.core.categories import category_index
from objnav_env.evaluation.rollout import rollout
from objnav_env.evaluation.shared import shared_env
from objnav_env.pipelines._parser import CommandParser

#: An instance labelled as the target in this many frames of an episode is a systematic error.
SYSTEMATIC_VIEWS = 3
#: Fewer falsely labelled cells of one instance in a frame do not count as a detection.
MIN_CELLS = 3


def false_target_views(
    perception: str,
    episodes: int,
    split: str = "val",
    min_cells: int = MIN_CELLS,
    progress: bool = True,
) -> list[Counter]:
    """Per episode: instance id → frames in which the model labelled at least ``min_cells``
    of its map cells as the target (goal instances and unlabelled structure excluded)."""
    env = shared_env(split=split, perception=perception)
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    per_episode = []
    for index in tqdm(range(episodes), desc=f"false targets ({perception})", disable=not progress):
        views: Counter = Counter()
        target, goals = -1, set()
        for step in rollout(env, policy, index):
            if step.index == 0:
                target = category_index(base.task.episode.target)
                goals = set(base.task.episode.goal_ids)
            labels = base.cells("labels").labels
            instances = base.last_instances
            wrong = (labels == target) & (instances > 0) & ~np.isin(instances, list(goals))
            ids, counts = np.unique(instances[wrong], return_counts=True)
            views.update(int(i) for i, n in zip(ids, counts) if n >= min_cells)
            if step.index > 0 and policy.arrived():
                break
        per_episode.append(views)
    env.close()
    return per_episode


def systematic_share(per_episode: list[Counter], views: int = SYSTEMATIC_VIEWS) -> dict[str, Any]:
    """Shares of false-target frames and instances that recur over >= ``views`` frames."""
    frames = sum(sum(c.values()) for c in per_episode)
    instances = sum(len(c) for c in per_episode)
    systematic_frames = sum(n for c in per_episode for n in c.values() if n >= views)
    systematic_instances = sum(1 for c in per_episode for n in c.values() if n >= views)
    return {
        "episodes": len(per_episode),
        "false_target_frames": frames,
        "false_target_instances": instances,
        "systematic_frame_share": round(systematic_frames / frames, 4) if frames else None,
        "systematic_instance_share": round(systematic_instances / instances, 4)
        if instances
        else None,
        "one_frame_instance_share": round(
            sum(1 for c in per_episode for n in c.values() if n == 1) / instances, 4
        )
        if instances
        else None,
        "views_threshold": views,
    }


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--perception", required=True, help="perception model name")
    parser.add_argument(
        "--episodes", type=int, default=60, help="first N val episodes (default 60)"
    )
    parser.add_argument(
        "--views",
        type=int,
        default=SYSTEMATIC_VIEWS,
        help="frames that make an error systematic (default 3)",
    )
    parser.add_argument("--out", type=Path, help="write the report JSON here")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.views < 1:
        parser.error("--episodes and --views must be >= 1")
    report = {
        "perception": args.perception,
        **systematic_share(
            false_target_views(args.perception, args.episodes, progress=not args.no_progress),
            args.views,
        ),
    }
    report["command"] = "python -m studies.error_analysis " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    print(json.dumps(report, indent=1))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
