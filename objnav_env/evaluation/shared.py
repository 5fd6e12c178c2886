"""Shared-trajectory evaluation: one rollout, every aggregator.

With a policy whose trajectory does not depend on perception (the shortest-path expert),
each step is rendered and perceived once and the same cells update all requested
aggregators. The env runs with ``end_on_found=False``; each aggregator's first found
decision is scored the way a separate run would score it (success, SPL and distance at
that step, detection counts up to it), and after it that aggregator stops updating. The
rollout goes on until every aggregator has decided or the step limit.

The ``ground_truth`` row always reads ground-truth semantics (the paper's first row);
label-only methods read the perception model's labels; probability methods read its
probabilities with or without the fitted temperature, as their spec says.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.core.categories import category_index
from objnav_env.mapping.aggregators.base import Aggregator
from objnav_env.mapping.aggregators.methods import MethodSpec, build_aggregator
from objnav_env.mapping.detections import DetectionCounter
from objnav_env.mapping.projection import CellObservation, Projector
from objnav_env.core.metrics import EpisodeTracker
from objnav_env.perception.ground_truth import GroundTruthPerception

#: Which gathered cells a row reads.
STREAMS = ("ground_truth", "labels", "calibrated", "uncalibrated")


def stream_of(spec: MethodSpec) -> str:
    """The cell stream a method configuration reads."""
    if spec.aggregator == "ground_truth":
        return "ground_truth"
    if not spec.uses_probabilities:
        return "labels"
    return "calibrated" if spec.calibrated else "uncalibrated"


@dataclass
class Row:
    """One aggregator driven along the shared trajectory.

    Attributes:
        key: result label (usually ``spec.key``; tuning uses one per trial).
        spec: the method configuration.
        perception: the perception model the row reports (``gt`` for ground_truth).
        aggregator: the built aggregator.
        stream: which gathered cells it reads (:data:`STREAMS`).
    """

    key: str
    spec: MethodSpec
    perception: str
    aggregator: Aggregator
    stream: str
    detections: DetectionCounter = field(default_factory=DetectionCounter)

    @classmethod
    def build(cls, spec: MethodSpec, perception: str, overrides: Mapping[str, Any] | None = None, key: str | None = None) -> Row:
        row_perception = spec.perception_of(perception)
        aggregator = build_aggregator(spec, row_perception, overrides)
        return cls(key or spec.key, spec, row_perception, aggregator, stream_of(spec))


@dataclass
class StepView:
    """What one step of the shared rollout exposes to the rows (and to feature collectors).

    Attributes:
        env: the unwrapped env.
        step: steps taken (0 after reset).
        cells: the gathered cells per stream, computed on first use.
    """

    env: Any
    step: int
    _cells: dict[str, CellObservation] = field(default_factory=dict)

    def cells(self, stream: str) -> CellObservation:
        if stream not in self._cells:
            env = self.env
            projected, output = env.last_projection, env.last_perception
            if stream == "ground_truth":
                gathered = Projector.gather(projected, GroundTruthPerception()(env.last_frame))
            elif stream == "labels":
                gathered = Projector.gather(projected, output, probabilities=False)
            elif output.logits is None:
                raise ValueError(f"perception {env.config.perception!r} gives no probabilities ({stream!r} rows need them)")
            else:
                gathered = Projector.gather(projected, output, None if stream == "calibrated" else 1.0)
            self._cells[stream] = gathered
        return self._cells[stream]


def shared_env(env_id: str = "ObjNav-v0", **kwargs: Any) -> gym.Env:
    """An env for shared rollouts: found decisions do not end episodes and the env's own
    aggregator is the cheapest one (its decisions are not used)."""
    task = dict(kwargs.pop("task", {}) or {})
    task["end_on_found"] = False
    kwargs.setdefault("aggregator", "latest")
    return gym.make(f"objnav_env:{env_id}", task=task, **kwargs)


def rollout(env: gym.Env, policy: Any, episode_index: int) -> Iterator[StepView]:
    """Yield a :class:`StepView` after the reset and after every step of one episode, until
    the step limit (consumers ``break`` to stop earlier)."""
    from objnav_env.evaluation.jobs import episode_seed

    base = env.unwrapped
    if base.config.task.end_on_found:
        raise ValueError("shared rollouts need an env made with task={'end_on_found': False} (see shared_env)")
    observation, _ = env.reset(seed=episode_seed(episode_index), options={"episode_index": episode_index})
    policy.reset()
    step = 0
    yield StepView(base, step)
    while True:
        observation, _, terminated, truncated, _ = env.step(policy.act(observation))
        step += 1
        yield StepView(base, step)
        if terminated or truncated:
            return


def run_shared_episode(env: gym.Env, policy: Any, rows: Sequence[Row], episode_index: int) -> dict[str, dict[str, Any]]:
    """Roll out one episode and score every row; returns ``{row.key: episode record}``."""
    base = env.unwrapped
    records: dict[str, dict[str, Any]] = {}
    active: list[Row] = []
    radius = base.config.task.found_radius
    for view in rollout(env, policy, episode_index):
        if view.step == 0:
            target = category_index(base.task.episode.target)
            for row in rows:
                row.aggregator.reset(base.map_grid, target)
                row.detections.reset(base.map_grid, base.detections.boxes)
            active = list(rows)
        xy = (base.pose.x, base.pose.y)
        for row in list(active):
            cells = view.cells(row.stream)
            row.aggregator.update(cells)
            row.detections.update(cells.cells, base.last_instances, row.aggregator.state.target_cells)
            if view.step > 0 and row.aggregator.found(xy, radius):
                records[row.key] = _record(base, row, view.step, found=True)
                active.remove(row)
        last_step = view.step
        if not active:
            break
    for row in active:  # the step limit
        records[row.key] = _record(base, row, last_step, found=False)
    return records


def _record(base: Any, row: Row, step: int, found: bool) -> dict[str, Any]:
    xy = (base.pose.x, base.pose.y)
    episode = base.task.episode
    tracker = EpisodeTracker(
        shortest_path=episode.geodesic_distance,
        path_length=base.path_length,
        found=found,
        success=found and base.task.is_success(xy),
    )
    record: dict[str, Any] = tracker.metrics(base.task.distance_to_goal(xy)) | row.detections.metrics()
    record.update(episode_id=episode.episode_id, scene=episode.scene, target=episode.target, steps=step)
    return record


def evaluate_shared(
    env: gym.Env,
    policy: Any,
    rows: Sequence[Row],
    episodes: Sequence[int],
    progress: bool = True,
    description: str = "shared",
    on_episode_end: Callable[[int, Sequence[Row], Any], None] | None = None,
) -> dict[str, list[dict[str, Any]]]:
    """Run ``episodes`` (indices into the env's split) once each and score every row.

    ``on_episode_end(index, rows, env)`` is called after each episode, while every row's
    aggregator still holds the map it decided on (for figures).

    Returns:
        ``{row.key: [episode record, ...]}`` in episode order.
    """
    keys = [row.key for row in rows]
    if len(set(keys)) != len(keys):
        raise ValueError(f"row keys must be unique, got {keys}")
    records: dict[str, list[dict[str, Any]]] = {key: [] for key in keys}
    bar = tqdm(list(episodes), desc=description, disable=not progress)
    for index in bar:
        for key, record in run_shared_episode(env, policy, rows, int(index)).items():
            records[key].append(record)
        if on_episode_end is not None:
            on_episode_end(int(index), rows, env.unwrapped)
        best = max(np.mean([r["success"] for r in recs]) for recs in records.values())
        bar.set_postfix(best_SR=f"{100 * best:.1f}%")
    return records

