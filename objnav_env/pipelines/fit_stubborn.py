"""Fit Stubborn's naive Bayes classifiers for one perception model.

The shortest-path expert drives 64 training episodes (spread over the training scenes);
at every step each cell shown as the target within the found radius of the agent is a
sample: its four evidence features (see :mod:`objnav_env.mapping.methods.stubborn`)
and whether it lies inside a GT box of a target instance. One Gaussian naive Bayes model
per target category is fitted and written to ``results/tuned/stubborn_<perception>.json``
(``--out`` elsewhere; ``--update-shipped`` replaces the shipped
``tuned/stubborn_<perception>.json``).
Collection in an episode ends when the expert arrives at its view point (the released
protocol's trajectory; ``--until-found``: two full look-arounds after ground truth would have
decided), or at the step limit.

``--negatives observed`` collects the way the paper's released code does
(``sem_objnav/obj_nav/mapper.py`` with ``--collect_nb_data``): every cell a step observes is a
sample, real where ground truth shows the target there, and cells that are not the target are
kept only from steps that see no target cell at all (the released ``if ~gt_goal_idx.any()``).
Its negatives are mostly floor and walls, not false detections, so the classifier learns
"target-like or not" rather than "real or false detection". It writes
``stubborn_observed_<perception>.json``, read by the ``stubborn_released`` method.

Example:
    python -m objnav_env.pipelines.fit_stubborn --perception seg_rgbd --update-shipped
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.evaluation.rollout import rollout, spread
from objnav_env.evaluation.shared import shared_env
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.methods.stubborn import (
    FEATURES,
    GaussianNaiveBayes,
    StubbornReleasedRule,
    StubbornRule,
)
from objnav_env.mapping.methods.tuning import TUNED_DIR
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser

#: Steps to keep collecting after ground truth would have decided (two 30-degree look-arounds).
EXTRA_STEPS = 24

#: What the false samples are: cells shown as the target that are not one (``detections``,
#: ours), or every observed cell that is not the target (``observed``, the released code's).
NEGATIVES = ("detections", "observed")


def collect(
    perception: str,
    episodes: int = 64,
    progress: bool = True,
    protocol: str = "arrival",
    negatives: str = "detections",
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Features and real/false labels per target category name.

    Under the ``"arrival"`` protocol each episode is collected up to the expert's arrival at
    its view point (the released protocol's trajectory); under ``"until_found"``, up to
    :data:`EXTRA_STEPS` after ground truth's first found decision. ``negatives`` is one of
    :data:`NEGATIVES` (the module docstring says what each collects).
    """
    if negatives not in NEGATIVES:
        raise ValueError(f"unknown negatives {negatives!r}; known: {', '.join(NEGATIVES)}")
    env = shared_env(split="train", perception=perception)
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    # A Stubborn method without a classifier computes the features only.
    collector = TrackedMethod("features", METHODS.build("stubborn"), "uncalibrated")
    truth = TrackedMethod("ground_truth", METHODS.build("ground_truth"), "ground_truth")
    base.attach_methods([collector, truth])
    samples: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {
        name: [] for name in TARGET_CATEGORIES
    }
    radius = base.config.task.found_radius
    indices = spread(episodes, len(base.episodes.episodes))
    for index in tqdm(indices, desc=f"stubborn features ({perception})", disable=not progress):
        stop_at = base.config.task.max_steps
        views_before = None
        for step in rollout(env, policy, index):
            if step.index >= stop_at:
                break
            xy = (base.pose.x, base.pose.y)
            if protocol == "arrival":
                if step.index > 0 and policy.arrived():
                    stop_at = step.index + 1  # this step is the last one collected
            elif step.index > 0 and not truth.frozen:
                truth.check_found(step.index, xy, radius, base.path_length)
                if truth.score.decided:
                    truth.frozen = True
                    stop_at = step.index + EXTRA_STEPS
            if negatives == "observed":
                views = collector.map.features[:, 0]
                if views_before is None:  # the map is sized at the episode's reset
                    views_before = np.zeros_like(views)
                observed = np.flatnonzero(views != views_before)
                views_before = views.copy()
                real = truth.map.state.target_cells[observed]
                keep = real if real.any() else np.ones_like(real)
                samples[base.task.episode.target].append(
                    (collector.map.features[observed[keep]], real[keep])
                )
                continue
            rows, cols = base.map_grid.window(xy, radius)
            candidates = collector.map.target_mask()[rows, cols]
            if not candidates.any():
                continue
            r, c = np.nonzero(candidates)
            flat = (r + rows.start) * base.map_grid.shape[1] + (c + cols.start)
            inside = collector.detections.inside_boxes(flat)
            samples[base.task.episode.target].append(
                (collector.map.features[flat].copy(), inside.copy())
            )
    env.close()
    return {
        name: (np.concatenate([f for f, _ in parts]), np.concatenate([y for _, y in parts]))
        for name, parts in samples.items()
        if parts
    }


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--perception", required=True, help="perception model (needs probabilities)"
    )
    parser.add_argument(
        "--episodes", type=int, default=64, help="training episodes to collect on (default 64)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        help=f"output file (default {RESULTS_DIR}/tuned/stubborn_<perception>.json)",
    )
    add_update_shipped(parser, "tuned/stubborn_<perception>.json")
    parser.add_argument(
        "--until-found",
        action="store_true",
        help="collect until 24 steps after ground truth's found decision (the old protocol) instead of until arrival",
    )
    parser.add_argument(
        "--negatives",
        choices=NEGATIVES,
        default="detections",
        help="false samples: cells shown as the target that are not one (detections, default), or "
        "every observed non-target cell, as the paper's released code collects "
        "(observed; writes stubborn_observed_<perception>.json for the stubborn_released method)",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    rule = StubbornReleasedRule if args.negatives == "observed" else StubbornRule
    prefix = rule.classifier_prefix
    name = f"{prefix}_{args.perception}.json"
    default = RESULTS_DIR / "tuned" / name
    shipped = TUNED_DIR / name
    out = output_path(parser, args.out, args.update_shipped, shipped=shipped, default=default)
    start = time.time()
    protocol = "until_found" if args.until_found else "arrival"
    data = collect(args.perception, args.episodes, not args.no_progress, protocol, args.negatives)
    models, counts = {}, {}
    for name, (features, real) in data.items():
        counts[name] = {"samples": len(real), "real": int(real.sum())}
        if real.any() and (~real).any():
            models[name] = GaussianNaiveBayes.fit(features, real).to_dict()
    missing = sorted(set(TARGET_CATEGORIES) - set(models))
    if missing:
        print(
            f"warning: no classifier for {missing} (not enough samples of both kinds)",
            file=sys.stderr,
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "perception": args.perception,
                "features": list(FEATURES),
                "command": "python -m objnav_env.pipelines.fit_stubborn "
                + " ".join(argv if argv is not None else sys.argv[1:]),
                "episodes": args.episodes,
                "protocol": protocol,
                "negatives": args.negatives,
                "samples": counts,
                "seconds": round(time.time() - start, 1),
                "categories": models,
            },
            indent=1,
        )
    )
    print(
        f"wrote {out}: "
        + ", ".join(f"{k} {v['real']}/{v['samples']} real" for k, v in counts.items())
    )


if __name__ == "__main__":
    main()
