"""Running policies over episodes and reporting the paper's metrics."""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.mapping.aggregators.methods import MethodSpec
from objnav_env.metrics import summarize

#: Columns of the printed results table, in order.
TABLE_COLUMNS = ("policy", "perception", "aggregator", "episodes", "SR", "FPR", "FNR", "FP", "FN", "SPL", "SoftSPL", "DTG")

#: The paper's table layout (method, ablation switches, metrics).
PAPER_COLUMNS = ("policy", "method", "perception", "calibrated", "uncertainty_found", "episodes", "SR", "FPR", "FNR", "FP", "FN", "SPL")


def row_labels(policy: str, perception: str, spec: MethodSpec) -> dict[str, Any]:
    """The identifying columns of a result row for one method configuration."""
    return {
        "policy": policy,
        "perception": perception,
        "aggregator": spec.aggregator,
        "method": spec.key,
        "calibrated": spec.calibrated,
        "uncertainty_found": bool(spec.uncertainty_found),
        "weighting": spec.weighting,
    }


def episode_seed(episode_index: int) -> int:
    """The reset seed of an evaluation episode: stochastic perception draws the same noise
    for an episode in every run, whichever method or rollout scheme evaluates it."""
    return 1_000_003 * 7 + int(episode_index)


def run_episode(env: gym.Env, policy: Any, episode_index: int, video: Path | None = None) -> dict[str, Any]:
    """Run one episode by index (seeded with :func:`episode_seed`); returns its metrics
    plus ids and step count.

    Args:
        env: an ObjNav env (wrappers allowed).
        policy: has ``reset()`` and ``act(observation)``.
        episode_index: index into the env's split.
        video: write an mp4 of ``env.render()`` frames here (needs ``render_mode="rgb_array"``).
    """
    observation, info = env.reset(seed=episode_seed(episode_index), options={"episode_index": episode_index})
    policy.reset()
    frames = [env.render()] if video is not None else []
    while True:
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        if video is not None:
            frames.append(env.render())
        if terminated or truncated:
            break
    if video is not None:
        write_video(frames, video)
    record = dict(info["metrics"])
    record.update(episode_id=info["episode_id"], scene=info["scene"], target=info["target"], steps=info["steps"])
    return record


def write_video(frames: Sequence[np.ndarray], path: Path, fps: int = 4) -> None:
    """Write RGB frames (H, W, 3) uint8 as an mp4 file."""
    import cv2

    frames = [f for f in frames if f is not None]
    if not frames:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    height, width = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    for frame in frames:
        writer.write(np.ascontiguousarray(frame[:, :, ::-1]))
    writer.release()


def evaluate(
    env: gym.Env,
    policy: Any,
    episodes: int,
    labels: dict[str, str],
    video_dir: Path | None = None,
    video_episodes: int = 3,
    progress: bool = True,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Run the first ``episodes`` episodes of the env's split; returns (table row, records)."""
    available = len(env.unwrapped.episodes.episodes)
    if not 1 <= episodes <= available:
        raise ValueError(f"episodes must be in [1, {available}] for this split, got {episodes}")
    records = []
    bar = tqdm(range(episodes), desc=" / ".join(labels.values()), disable=not progress)
    for index in bar:
        video = video_dir / f"episode_{index:04d}.mp4" if video_dir is not None and index < video_episodes else None
        records.append(run_episode(env, policy, index, video))
        bar.set_postfix(SR=f"{100 * np.mean([r['success'] for r in records]):.1f}%")
    row = {**labels, **summarize(records)}
    return row, records


def format_table(rows: Sequence[dict[str, Any]], columns: Sequence[str] = TABLE_COLUMNS) -> str:
    """A plain-text table of result rows."""
    cells = [[_format(row.get(c, "")) for c in columns] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(columns, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths)) for r in cells]
    return "\n".join(lines)


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.2f}"
    return "" if value is None else str(value)


def write_results(path: Path, rows: Sequence[dict[str, Any]], records: dict[str, list[dict[str, Any]]]) -> Path:
    """Write ``{"rows": [...], "episodes": {...}}`` JSON (rates in percent) and the rows as
    a CSV beside it (same name, ``.csv``); returns the CSV path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"rows": list(rows), "episodes": records}, indent=1))
    csv_path = path.with_suffix(".csv")
    columns = list(dict.fromkeys(key for row in rows for key in row))
    with csv_path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, columns)
        writer.writeheader()
        writer.writerows(rows)
    return csv_path


def method_env_kwargs(spec: MethodSpec, perception: str) -> dict[str, Any]:
    """``gymnasium.make`` options that run one method configuration on its own."""
    kwargs: dict[str, Any] = {
        "perception": "gt" if spec.aggregator == "ground_truth" else perception,
        "aggregator": spec.aggregator,
        "calibrated": spec.calibrated,
        "uncertainty_found": spec.uncertainty_found,
    }
    if spec.weighting is not None:
        kwargs["aggregator_params"] = {"weighting": spec.weighting}
    return kwargs


def supported_specs(specs: Sequence[MethodSpec], provides_probabilities: bool) -> list[MethodSpec]:
    """The configurations a perception model can drive (label-only models: label methods)."""
    return [s for s in specs if provides_probabilities or not s.uses_probabilities]


def evaluate_methods(
    env_id: str,
    policy: str,
    perception: str,
    specs: Sequence[MethodSpec],
    split: str,
    episodes: int,
    env_options: dict[str, Any] | None = None,
    shared: bool | None = None,
    progress: bool = True,
    on_episode_end: Any = None,
    policy_kwargs: dict[str, Any] | None = None,
) -> tuple[list[dict[str, Any]], dict[str, list[dict[str, Any]]]]:
    """Evaluate several method configurations of one perception model.

    A policy with ``perception_independent = True`` (the expert) drives all of them along
    one shared rollout per episode (:mod:`objnav_env.shared_trajectory`); any other policy
    gets one rollout per configuration, since its trajectory depends on the map.

    Args:
        env_id: registered env ID (without the ``objnav_env:`` prefix).
        policy: policy registry name.
        perception: perception model name.
        specs: the configurations (see ``PAPER_ROWS``).
        split: episode split.
        episodes: the first ``episodes`` episodes of the split.
        env_options: further ``gymnasium.make`` options (e.g. ``task``).
        shared: force (True) or forbid (False) the shared rollout; None decides by policy.
        progress: show progress bars.
        on_episode_end: shared rollouts only: called as ``f(index, rows, env)`` after each episode.
        policy_kwargs: further arguments of the policy (e.g. a PPO ``checkpoint``); a policy
            with an ``env_options(**policy_kwargs)`` static method adds the env options it needs.

    Returns:
        (table rows, ``{method key: [episode record, ...]}``).
    """
    from agents import POLICIES
    from objnav_env.shared_trajectory import (
        Row,
        evaluate_shared,
        result_rows,
        shared_env,
    )

    policy_kwargs = dict(policy_kwargs or {})
    policy_type = POLICIES.get(policy)
    needed = getattr(policy_type, "env_options", None)
    env_options = {**(needed(**policy_kwargs) if needed else {}), **dict(env_options or {})}
    if shared is None:
        shared = bool(getattr(policy_type, "perception_independent", False)) and len(specs) > 1
    if shared and not getattr(policy_type, "perception_independent", False):
        raise ValueError(f"policy {policy!r} depends on perception; its methods cannot share a rollout")
    if shared:
        env = shared_env(env_id, split=split, perception=perception, **env_options)
        try:
            available = len(env.unwrapped.episodes.episodes)
            if not 1 <= episodes <= available:
                raise ValueError(f"episodes must be in [1, {available}] for this split, got {episodes}")
            rows = [Row.build(spec, perception) for spec in specs]
            records = evaluate_shared(env, POLICIES.build(policy, env=env, **policy_kwargs), rows, range(episodes), progress, description=f"{policy} / {perception} / {len(rows)} methods", on_episode_end=on_episode_end)
        finally:
            env.close()
        return result_rows(rows, records, policy), records
    table, all_records = [], {}
    for spec in specs:
        env = gym.make(f"objnav_env:{env_id}", split=split, **method_env_kwargs(spec, perception), **env_options)
        try:
            labels = row_labels(policy, "gt" if spec.aggregator == "ground_truth" else perception, spec)
            row, records = evaluate(env, POLICIES.build(policy, env=env, **policy_kwargs), episodes, {"policy": policy, "method": spec.key}, progress=progress)
        finally:
            env.close()
        table.append(labels | {k: v for k, v in row.items() if k not in ("policy", "method")})
        all_records[spec.key] = records
    return table, all_records
