"""Aggregation cost per frame, and shared-trajectory evaluation against one method.

``python benchmarks/methods.py`` records the expert's frames on val episodes with the
learned RGB-D model, then, on exactly those frames:

1. times projection and gathering (once per frame, shared by every method) and each
   method's update, in milliseconds per frame, next to the render time;
2. times the shared rollout of all the paper's rows against the same rollout with one
   method, per step (both runs take the same steps: the step limit ends every episode).

``--quick`` runs one short episode (a few seconds; the same code paths).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from objnav_env.agents import POLICIES
from objnav_env.core.categories import category_index
from objnav_env.evaluation.rollout import rollout
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.mapping.methods.configs import PAPER_ROWS
from objnav_env.mapping.pipeline import STREAMS, TrackedMethod

#: (episodes, steps per episode) of ``--quick``.
QUICK = (1, 8)


def per_frame_costs(
    perception: str, episodes: int, steps: int, verbose: bool = True, renderer: str = "auto"
) -> dict[str, float]:
    """Per-frame costs on the expert's frames, milliseconds per frame.

    Args:
        perception: perception model name.
        episodes: val episodes to record (from index 0).
        steps: step limit per episode.
        verbose: print the table.
        renderer: the env's ``renderer`` option.

    Returns:
        ``render`` (one :meth:`~objnav_env.sim.simulator.Simulator.render`), ``projection``,
        ``gather`` (mean over the cell streams the env had not gathered already) and each paper
        row's update (keyed by the row's key), ms per frame.
    """
    env = shared_env(
        split="val", perception=perception, task={"max_steps": steps}, renderer=renderer
    )
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    views = []  # (episode index, target index, gathered streams, projection s, render s, gather s per stream)
    for index in range(episodes):
        for _ in rollout(env, policy, index):
            pose = base.pose
            started = time.perf_counter()
            frame = base.sim.render(pose.x, pose.y, pose.yaw)
            render = time.perf_counter() - started
            started = time.perf_counter()
            base.mapper.projector.project(frame.depth, frame.pose)
            project = time.perf_counter() - started
            main_stream = base.mapper.main.stream  # gathered by the env's step already (cached)
            streams = {main_stream: base.mapper.cells(main_stream)}
            started = time.perf_counter()
            for stream in STREAMS:
                if stream != main_stream:
                    streams[stream] = base.mapper.cells(stream)
            gather = (time.perf_counter() - started) / (len(STREAMS) - 1)
            views.append(
                (index, category_index(base.task.episode.target), streams, project, render, gather)
            )
    costs = {
        "render": 1e3 * float(np.mean([v[4] for v in views])),
        "projection": 1e3 * float(np.mean([v[3] for v in views])),
        "gather": 1e3 * float(np.mean([v[5] for v in views])),
    }
    if verbose:
        print(
            f"{len(views)} frames, {episodes} val episodes, perception {perception}, renderer {base.renderer}, "
            f"map {base.map_grid.shape} cells"
        )
        print(
            f"render {costs['render']:.2f} ms/frame, projection {costs['projection']:.2f} ms, "
            f"gather (per stream) {costs['gather']:.2f} ms"
        )
        print(f"{'method':32s} update ms/frame")
    for spec in PAPER_ROWS:
        row = TrackedMethod.build(spec, perception)
        elapsed, current = 0.0, None
        for index, target, streams, *_ in views:
            if index != current:
                row.map.reset(base.map_grid, target)
                current = index
            cells = streams[row.stream]
            started = time.perf_counter()
            row.map.update(cells)
            row.map.found((base.pose.x, base.pose.y), 0.9)
            elapsed += time.perf_counter() - started
        costs[spec.key] = 1e3 * elapsed / len(views)
        if verbose:
            print(f"{spec.key:32s} {costs[spec.key]:8.3f}")
    env.close()
    return costs


def shared_ratio(
    perception: str, episodes: int, steps: int, verbose: bool = True, renderer: str = "auto"
) -> dict[str, float]:
    """The shared rollout with every paper row against the same rollout with one row.

    Each episode is forced to the step limit (a tiny found radius), so both runs take the
    same steps; the two runs alternate episode by episode (two envs), so that drifts of the
    machine's speed hit both.

    Args:
        perception: perception model name.
        episodes: val episodes (from index 0).
        steps: step limit per episode.
        verbose: print the table.
        renderer: the env's ``renderer`` option.

    Returns:
        ``one`` and ``all``: milliseconds per step with one row (``latest``) and with every row;
        ``ratio``: all / one.
    """
    specs = {
        "one method (latest)": [s for s in PAPER_ROWS if s.key == "latest"],
        "all methods": list(PAPER_ROWS),
    }
    task = {"max_steps": steps, "found_radius": 0.01}
    envs = {
        label: shared_env(split="val", perception=perception, task=task, renderer=renderer)
        for label in specs
    }
    policies = {label: POLICIES.build("shortest_path", env=env) for label, env in envs.items()}
    rows = {
        label: [TrackedMethod.build(s, perception) for s in row_specs]
        for label, row_specs in specs.items()
    }
    elapsed, taken = dict.fromkeys(specs, 0.0), dict.fromkeys(specs, 0)
    for index in range(episodes):
        for label, env in envs.items():
            started = time.perf_counter()
            records = evaluate_shared(env, policies[label], rows[label], [index], progress=False)
            elapsed[label] += time.perf_counter() - started
            taken[label] += sum(r["steps"] for r in records[rows[label][0].key])
    for env in envs.values():
        env.close()
    timings = {label: elapsed[label] / taken[label] for label in specs}
    if verbose:
        for label in specs:
            print(f"{label:22s} {1e3 * timings[label]:7.2f} ms/step over {taken[label]} steps")
    ratio = timings["all methods"] / timings["one method (latest)"]
    if verbose:
        print(f"all methods / one method: {ratio:.2f}")
    return {
        "one": 1e3 * timings["one method (latest)"],
        "all": 1e3 * timings["all methods"],
        "ratio": ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--perception", default="seg_rgbd")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--steps", type=int, default=60, help="step limit per episode")
    parser.add_argument(
        "--renderer", default="auto", help="the env's renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"{QUICK[0]} episode of {QUICK[1]} steps (a smoke test)",
    )
    args = parser.parse_args()
    episodes, steps = QUICK if args.quick else (args.episodes, args.steps)
    per_frame_costs(args.perception, episodes, steps, renderer=args.renderer)
    shared_ratio(args.perception, episodes, steps, renderer=args.renderer)


if __name__ == "__main__":
    main()
