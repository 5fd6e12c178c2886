"""Running policies over episodes and reporting the paper's metrics."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.metrics import summarize

#: Columns of the printed results table, in order.
TABLE_COLUMNS = ("policy", "perception", "aggregator", "episodes", "SR", "FPR", "FNR", "SPL", "SoftSPL", "DTG")


def run_episode(env: gym.Env, policy: Any, episode_index: int, video: Path | None = None) -> dict[str, Any]:
    """Run one episode by index; returns its metrics plus ids and step count.

    Args:
        env: an ObjNav env (wrappers allowed).
        policy: has ``reset()`` and ``act(observation)``.
        episode_index: index into the env's split.
        video: write an mp4 of ``env.render()`` frames here (needs ``render_mode="rgb_array"``).
    """
    observation, info = env.reset(options={"episode_index": episode_index})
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
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


def write_results(path: Path, rows: Sequence[dict[str, Any]], records: dict[str, list[dict[str, Any]]]) -> None:
    """Write ``{"rows": [...], "episodes": {...}}`` JSON (rates in percent)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"rows": list(rows), "episodes": records}, indent=1))
