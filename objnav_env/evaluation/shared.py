"""Shared-trajectory evaluation: one rollout, every method.

With a policy whose trajectory does not depend on perception (the shortest-path expert),
each step is rendered and perceived once and the same cells update all requested
methods: they are attached to the env's :class:`~objnav_env.mapping.pipeline.MapPipeline`
as :class:`~objnav_env.mapping.pipeline.TrackedMethod` s. The env runs with
``end_on_found=False``; each method's first found decision is scored by the same
:class:`~objnav_env.task.scoring.FoundDecisionScorer` the env uses for its own, and after
it that method's map freezes. The rollout goes on until every method has decided or the
step limit.

The ``ground_truth`` row always reads ground-truth semantics (the paper's first row);
label-only methods read the perception model's labels; probability methods read its
probabilities with or without the fitted temperature, as their spec says.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.agents.base import Policy
from objnav_env.envs.config import horizon_option
from objnav_env.envs.objnav_env import ObjNavEnv
from objnav_env.evaluation.rollout import Capture, rollout, write_video
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.task.scoring import PROTOCOLS, EpisodeScorer


def shared_env(env_id: str = "ObjNav-v0", **kwargs: Any) -> gym.Env:
    """An env for shared rollouts: found decisions do not end episodes and the env's own
    method is the cheapest one (its decisions are not used)."""
    task = dict(kwargs.pop("task", {}) or {})
    task["end_on_found"] = False
    kwargs.setdefault("method", "latest")
    return gym.make(f"objnav_env:{env_id}", task=task, **horizon_option(task), **kwargs)


def _check_shared(base: ObjNavEnv) -> None:
    if base.config.task.end_on_found:
        raise ValueError(
            "shared rollouts need an env made with task={'end_on_found': False} (see shared_env)"
        )


def run_shared_episode(
    env: gym.Env,
    policy: Policy,
    rows: Sequence[TrackedMethod],
    episode_index: int,
    protocol: str = "until_found",
    capture: Capture | None = None,
) -> dict[str, dict[str, Any]]:
    """Roll out one episode and score every row; returns ``{row.key: episode record}``.

    The rows are attached to the env's map pipeline for the episode (and stay attached
    afterwards, holding the maps they decided on, until the next call); the env's own map
    may be one of them (a separate rollout scored by ``protocol``).

    Args:
        protocol: a :data:`~objnav_env.task.scoring.PROTOCOLS` name: ``"until_found"`` (each
            row's first found decision ends its episode) or ``"arrival"`` (the released
            shortest-path protocol; needs a policy with ``arrived()``).
        capture: film the episode (``render_mode="rgb_array"``) or record every row in Rerun.
    """
    base: ObjNavEnv = env.unwrapped
    _check_shared(base)
    PROTOCOLS.get(protocol)
    uses_arrival = protocol == "arrival"
    if uses_arrival and not policy.knows_arrival:
        raise ValueError(
            f"the {protocol!r} protocol needs a policy that knows when it has arrived (e.g. shortest_path)"
        )
    base.attach_methods([row for row in rows if row is not base.main_method])
    radius = base.config.task.found_radius
    scorers: dict[str, EpisodeScorer] = {}
    noted: set[str] = set()
    last = 0
    frames = []
    video = capture.video(episode_index) if capture is not None else None
    recording = capture.recording(episode_index) if capture is not None else None
    recorder = None
    for step in rollout(env, policy, episode_index):
        last = step.index
        if video is not None:
            frames.append(env.render())
        if recording is not None:
            if step.index == 0:
                from objnav_env.evaluation.recording import EpisodeRecorder

                recorder = EpisodeRecorder(recording, env, rows, map_every=capture.map_every)
            recorder.log_step(step.index, step.info.get("distance_to_goal"))
        if step.index == 0:
            scorers = {row.key: PROTOCOLS.build(protocol, task=base.task) for row in rows}
            continue
        xy = (base.pose.x, base.pose.y)
        arrived = uses_arrival and policy.arrived()
        for row in rows:
            scorer = scorers[row.key]
            if not scorer.done:
                scorer.observe(
                    step.index,
                    xy,
                    base.path_length,
                    row.map.found(xy, radius),
                    row.detections.metrics,
                    arrived,
                )
                if scorer.decision_step is not None and row.key not in noted:
                    # This protocol's decision, even where the env noted its own for its map.
                    row.note_decision(scorer.decision_step, xy, radius, replace=True)
                    noted.add(row.key)
                    if recorder is not None:
                        recorder.log_decision(
                            row.key,
                            scorer.decision_step,
                            base.task.is_success(xy),
                            str(row.telemetry_metrics(step.index)["accepted_category"]),
                        )
                row.frozen = scorer.done
        if all(scorer.done for scorer in scorers.values()):
            break
    if video is not None:
        write_video(frames, video)
    xy = (base.pose.x, base.pose.y)
    episode = base.task.episode
    records = {}
    for row in rows:
        scorer = scorers[row.key]
        record: dict[str, Any] = scorer.metrics(xy, base.path_length, row.detections.metrics())
        steps = scorer.step if scorer.done else last
        record.update(row.telemetry_metrics(steps))
        record.update(
            episode_id=episode.episode_id, scene=episode.scene, target=episode.target, steps=steps
        )
        records[row.key] = record
    if recorder is not None:
        recorder.close(records)
    return records


def evaluate_shared(
    env: gym.Env,
    policy: Policy,
    rows: Sequence[TrackedMethod],
    episodes: Sequence[int],
    progress: bool = True,
    description: str = "shared",
    on_episode_end: Callable[[int, Sequence[TrackedMethod], ObjNavEnv], None] | None = None,
    protocol: str = "until_found",
    capture: Capture | None = None,
    on_records: Callable[[int, dict[str, dict[str, Any]]], None] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Run ``episodes`` (indices into the env's split) once each and score every row
    by ``protocol`` (see :func:`run_shared_episode`).

    ``on_episode_end(index, rows, env)`` is called after each episode, while every row's
    method still holds the map it decided on (for figures), and ``on_records(index,
    {row key: record})`` with the episode's records (e.g. to log them). ``capture`` films or
    records the first episodes.

    Returns:
        ``{row.key: [episode record, ...]}`` in episode order.
    """
    _check_shared(env.unwrapped)
    keys = [row.key for row in rows]
    if len(set(keys)) != len(keys):
        raise ValueError(f"row keys must be unique, got {keys}")
    records: dict[str, list[dict[str, Any]]] = {key: [] for key in keys}
    bar = tqdm(list(episodes), desc=description, disable=not progress)
    try:
        for index in bar:
            episode_records = run_shared_episode(env, policy, rows, int(index), protocol, capture)
            for key, record in episode_records.items():
                records[key].append(record)
            if on_records is not None:
                on_records(int(index), episode_records)
            if on_episode_end is not None:
                on_episode_end(int(index), rows, env.unwrapped)
            best = max(np.mean([r["success"] for r in recs]) for recs in records.values())
            bar.set_postfix(best_SR=f"{100 * best:.1f}%")
    finally:
        env.unwrapped.detach_methods()
    return records
