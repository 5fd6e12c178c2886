"""Aggregation cost per frame, and shared-trajectory evaluation against one method.

``python benchmarks/aggregators.py`` records the expert's frames on val episodes with the
learned RGB-D model, then, on exactly those frames:

1. times projection and gathering (once per frame, shared by every method) and each
   method's update, in milliseconds per frame, next to the render time;
2. times the shared rollout of all the paper's rows against the same rollout with one
   method, per step (both runs take the same steps: the step limit ends every episode).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from objnav_env.agents import POLICIES

from objnav_env.core.categories import category_index
from objnav_env.evaluation.shared import Row, evaluate_shared, rollout, shared_env
from objnav_env.mapping.aggregators.methods import PAPER_ROWS


def per_frame_costs(perception: str, episodes: int, steps: int, verbose: bool = True) -> dict[str, float]:
    """Milliseconds per frame: ``render``, ``projection``, ``gather`` (per stream) and each
    paper row's update (keyed by the row's key), on the expert's frames."""
    env = shared_env(split="val", perception=perception, task={"max_steps": steps})
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    views = []  # (episode target, gathered streams, projection ms, render ms)
    for index in range(episodes):
        for view in rollout(env, policy, index):
            pose = base.pose
            started = time.perf_counter()
            frame = base.sim.render(pose.x, pose.y, pose.yaw)
            render = time.perf_counter() - started
            started = time.perf_counter()
            base.projector.project(frame.depth, frame.pose)
            project = time.perf_counter() - started
            started = time.perf_counter()
            streams = {s: view.cells(s) for s in ("ground_truth", "labels", "calibrated", "uncalibrated")}
            gather = (time.perf_counter() - started) / 4
            views.append((index, category_index(base.task.episode.target), streams, project, render, gather))
    costs = {
        "render": 1e3 * float(np.mean([v[4] for v in views])),
        "projection": 1e3 * float(np.mean([v[3] for v in views])),
        "gather": 1e3 * float(np.mean([v[5] for v in views])),
    }
    if verbose:
        print(f"{len(views)} frames, {episodes} val episodes, perception {perception}, map {base.map_grid.shape} cells")
        print(f"render {costs['render']:.2f} ms/frame, projection {costs['projection']:.2f} ms, "
              f"gather (per stream) {costs['gather']:.2f} ms")
        print(f"{'method':32s} update ms/frame")
    for spec in PAPER_ROWS:
        row = Row.build(spec, perception)
        elapsed, current = 0.0, None
        for index, target, streams, *_ in views:
            if index != current:
                row.aggregator.reset(base.map_grid, target)
                current = index
            cells = streams[row.stream]
            started = time.perf_counter()
            row.aggregator.update(cells)
            row.aggregator.found((base.pose.x, base.pose.y), 0.9)
            elapsed += time.perf_counter() - started
        costs[spec.key] = 1e3 * elapsed / len(views)
        if verbose:
            print(f"{spec.key:32s} {costs[spec.key]:8.3f}")
    env.close()
    return costs


def shared_ratio(perception: str, episodes: int, steps: int, verbose: bool = True) -> dict[str, float]:
    """Milliseconds per step of the shared rollout with every row (``all``) and with one row
    (``one``), and their ``ratio``; each episode is forced to the step limit so both runs
    take the same steps."""
    timings = {}
    for label, specs in (("one method (latest)", [s for s in PAPER_ROWS if s.key == "latest"]), ("all methods", list(PAPER_ROWS))):
        env = shared_env(split="val", perception=perception, task={"max_steps": steps, "found_radius": 0.01})
        policy = POLICIES.build("shortest_path", env=env)
        rows = [Row.build(s, perception) for s in specs]
        started = time.perf_counter()
        records = evaluate_shared(env, policy, rows, range(episodes), progress=False)
        total_steps = sum(r["steps"] for r in records[rows[0].key])
        timings[label] = (time.perf_counter() - started) / total_steps
        env.close()
        if verbose:
            print(f"{label:22s} {1e3 * timings[label]:7.2f} ms/step over {total_steps} steps")
    ratio = timings["all methods"] / timings["one method (latest)"]
    if verbose:
        print(f"all methods / one method: {ratio:.2f}")
    return {"one": 1e3 * timings["one method (latest)"], "all": 1e3 * timings["all methods"], "ratio": ratio}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--perception", default="seg_rgbd")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--steps", type=int, default=60)
    args = parser.parse_args()
    per_frame_costs(args.perception, args.episodes, args.steps)
    shared_ratio(args.perception, args.episodes, args.steps)


if __name__ == "__main__":
    main()
