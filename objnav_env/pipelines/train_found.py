"""Fit a learned found decision (:class:`~objnav_env.agents.found_decision.FoundModel`) on training apartments.

The verifying frontier explorer searches the training split with the given perception
model and method. ``--collector rule``: the method's own rule ends its episodes, so the
data covers the candidates it verifies until the rule first accepts one (few rows for a
loose rule). ``--collector verify_all``: every cluster is a candidate and no decision is
raised, so the explorer verifies each one it meets and searches on to the step limit. At every step, each target
cluster within the found radius of the agent becomes a row: its features (what a found
decision there could read) and its label, whether it lies on a target instance (a GT box,
the paper's #FP definition). A logistic regression is fitted on the first 80 % of the
episodes and its precision and recall reported on the rest; the model written is refitted
on all of them. It goes to ``results/found/`` (``--out`` elsewhere); ``--update-shipped`` replaces
the shipped model in ``agents/found/``.

Example:
    python -m objnav_env.pipelines.train_found --perception seg_rgbd --method weighted_averaging \\
        --tuning search --episodes 300 --workers 2 --update-shipped
"""

from __future__ import annotations

import json
import multiprocessing
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import objnav_env  # noqa: F401  (registers the env IDs)
from objnav_env.agents import POLICIES
from objnav_env.agents.found_decision import (
    FEATURES,
    MODEL_DIR,
    FoundModel,
    LearnedFoundPlanner,
    cluster_features,
    default_found_model,
    fit_logistic,
    target_clusters,
)
from objnav_env.agents.frontier_explorer import FrontierExplorer
from objnav_env.core.shards import EpisodeShards
from objnav_env.evaluation.jobs import method_env_kwargs
from objnav_env.evaluation.rollout import rollout
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.mapping.verifying_planner import VerifyingPlanner
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser


def cluster_rows(env: gym.Env) -> tuple[np.ndarray, np.ndarray]:
    """Features and labels of the target clusters within the found radius of the agent now."""
    base = env.unwrapped
    belief = base.method_map.belief()
    grid = base.map_grid
    count, labels = target_clusters(belief, grid.cell_size)
    if count <= 1:
        return np.zeros((0, len(FEATURES))), np.zeros(0, dtype=bool)
    xs, ys = grid.cell_centres()
    rows, cols = np.nonzero(labels)
    index = labels[rows, cols]
    near = np.full(count, np.inf)
    np.minimum.at(near, index, np.hypot(xs[cols] - base.pose.x, ys[rows] - base.pose.y))
    inside = np.zeros(count, dtype=bool)
    flat = np.ravel_multi_index((rows, cols), grid.shape)
    np.logical_or.at(inside, index, base.detections.inside_boxes(flat))
    chosen = np.nonzero(near[1:] <= base.config.task.found_radius)[0]
    return cluster_features(belief, count, labels)[chosen], inside[1:][chosen]


def collector_policy(env: gym.Env, collector: str):
    """The data-collecting policy (see the module docstring)."""
    if collector == "rule":
        return POLICIES.build("frontier_verify", env=env)
    n = len(FEATURES)
    reject_all = FoundModel("", "", "", (0.0,) * n, (1.0,) * n, (0.0,) * n, -50.0)
    return FrontierExplorer(
        env, LearnedFoundPlanner(VerifyingPlanner(), reject_all), with_belief=True
    )


def collect(job: tuple[dict, list[int], str, Path]) -> None:
    """Collect the rows of the given training episodes (one worker's share) into the shard
    folder, one shard per episode as it ends; episodes already there are skipped."""
    env_kwargs, episodes, collector, folder = job
    shards = EpisodeShards(folder, shard_settings(env_kwargs, collector))
    if collector == "verify_all":
        env_kwargs = {**env_kwargs, "found_decision": "policy"}
    env = gym.make("objnav_env:ObjNav-v0", **env_kwargs)
    policy = collector_policy(env, collector)
    for episode in episodes:
        if shards.has(episode):
            continue
        features, labels = [np.zeros((0, len(FEATURES)))], [np.zeros(0, dtype=bool)]
        for step in rollout(env, policy, episode):
            if step.index == 0:
                continue
            x, y = cluster_rows(env)
            features.append(x)
            labels.append(y)
        rows = np.concatenate(features)
        shards.save(
            episode,
            {
                "features": rows,
                "labels": np.concatenate(labels),
                "episodes": np.full(len(rows), episode),
            },
        )
    env.close()


def shard_settings(env_kwargs: dict, collector: str) -> dict:
    """What identifies a found-data collection's shards."""
    return {"env": env_kwargs, "collector": collector, "features": list(FEATURES)}


def precision_recall(
    model: FoundModel, features: np.ndarray, labels: np.ndarray
) -> dict[str, float]:
    accepted = model.probabilities(features) >= model.threshold
    true = np.count_nonzero(accepted & labels)
    return {
        "precision": true / max(np.count_nonzero(accepted), 1),
        "recall": true / max(np.count_nonzero(labels), 1),
        "rows": len(labels),
        "positives": int(np.count_nonzero(labels)),
    }


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.splitlines()[0])
    parser.add_argument("--perception", default="seg_rgbd")
    parser.add_argument(
        "--method",
        default="weighted_averaging",
        help="method key, e.g. weighted_averaging/complement (default %(default)s)",
    )
    parser.add_argument("--tuning", default="search", choices=("shortest_path", "search"))
    parser.add_argument("--episodes", type=int, default=300, help="first N training episodes")
    parser.add_argument("--max-steps", type=int, default=500)
    parser.add_argument(
        "--threshold", type=float, default=0.5, help="accept clusters at or above this probability"
    )
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument(
        "--collector",
        default="rule",
        choices=("rule", "verify_all"),
        help="how the data are collected (see above)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        help=f"model JSON (default {RESULTS_DIR}/found/<perception>_<method>[.<tuning>].json)",
    )
    add_update_shipped(parser, "agents/found/<perception>_<method>[.<tuning>].json")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 5:
        parser.error("--episodes must be >= 5 (a fifth is held out)")
    spec = MethodConfig.parse(args.method)
    name = f"{default_found_model(args.perception, spec.key, args.tuning)}.json"
    default = RESULTS_DIR / "found" / name
    shipped = MODEL_DIR / name
    out = output_path(parser, args.out, args.update_shipped, shipped=shipped, default=default)
    env_kwargs = {
        "split": "train",
        "perception": args.perception,
        **method_env_kwargs(spec, args.perception),
        "tuning": args.tuning,
        "task": {"max_steps": args.max_steps},
        "max_episode_steps": args.max_steps,
    }
    shares = [list(range(args.episodes))[k :: args.workers] for k in range(args.workers)]
    start = time.time()
    # Each finished episode is kept as a shard: the same command after a kill collects only the rest.
    folder = out.with_name(out.name + ".parts")
    shards = EpisodeShards(folder, shard_settings(env_kwargs, args.collector))
    jobs = [(env_kwargs, share, args.collector, folder) for share in shares]
    # Spawned, not forked, workers: a child forked after this process ran torch can deadlock in
    # its first OpenMP region (GNU OpenMP is not fork-safe).
    with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(
            tqdm(
                pool.map(collect, jobs),
                total=len(shares),
                desc="found data",
                disable=args.no_progress,
            )
        )
    parts = [shards.load(episode) for episode in range(args.episodes)]
    features = np.concatenate([p["features"] for p in parts])
    labels = np.concatenate([p["labels"] for p in parts])
    episodes = np.concatenate([p["episodes"] for p in parts])
    held_out = episodes >= int(0.8 * args.episodes)

    def fitted(mask: np.ndarray, note: dict) -> FoundModel:
        mean, scale, weights, bias = fit_logistic(features[mask], labels[mask])
        return FoundModel(
            spec.key,
            args.perception,
            args.tuning,
            tuple(mean),
            tuple(scale),
            tuple(weights),
            bias,
            args.threshold,
            note,
        )

    check = precision_recall(fitted(~held_out, {}), features[held_out], labels[held_out])
    rule = features[held_out][:, FEATURES.index("accepted_fraction")] > 0
    rule_precision = np.count_nonzero(rule & labels[held_out]) / max(np.count_nonzero(rule), 1)
    note = {
        "split": "train",
        "collector": args.collector,
        "episodes": args.episodes,
        "max_steps": args.max_steps,
        "rows": len(labels),
        "positives": int(labels.sum()),
        "held_out": check
        | {
            "rule_precision": rule_precision,
            "rule_recall": np.count_nonzero(rule & labels[held_out])
            / max(int(labels[held_out].sum()), 1),
        },
        "command": "python -m objnav_env.pipelines.train_found "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "seconds": round(time.time() - start, 1),
    }
    model = fitted(np.ones(len(labels), dtype=bool), note)
    model.save(out)
    shutil.rmtree(folder)
    print(json.dumps(note, indent=2, default=float))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
