"""The episode loop: one :func:`rollout` that every evaluation and pipeline drives.

Every episode is reset by index with :func:`episode_seed` (unless a caller passes its own
seed), so an episode's frames, perception noise and metrics do not depend on which job,
process or machine runs it, nor on what ran before.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.agents.base import Policy
from objnav_env.envs.info import episode_record


def episode_seed(episode_index: int) -> int:
    """The reset seed of an evaluation episode: stochastic perception draws the same noise
    for an episode in every run, whichever method or rollout scheme evaluates it."""
    return 1_000_003 * 7 + int(episode_index)


@dataclass(frozen=True)
class Step:
    """One step of an episode, as :func:`rollout` yields it.

    Attributes:
        index: steps taken so far (0: right after the reset).
        observation: the observation after this step (after the reset at index 0).
        info: the info of that step (of the reset at index 0).
        action: the action taken (None at index 0).
        previous_observation: the observation the action was chosen from (None at index 0).
        reward: the step's reward (0 at index 0).
        terminated: the env ended the episode (a found decision).
        truncated: the step limit ended it.
    """

    index: int
    observation: Any
    info: dict[str, Any] = field(default_factory=dict)
    action: Any = None
    previous_observation: Any = None
    reward: float = 0.0
    terminated: bool = False
    truncated: bool = False

    @property
    def done(self) -> bool:
        """The episode has ended with this step."""
        return self.terminated or self.truncated


def rollout(
    env: gym.Env, policy: Policy, episode_index: int, seed: int | None = None
) -> Iterator[Step]:
    """Run one episode of the env's split, chosen by index; yield the reset and every step.

    Consumers may stop early (``break``); otherwise the generator ends with the step that
    ends the episode.

    Args:
        env: an ObjNav env (wrappers allowed).
        policy: a :class:`~objnav_env.agents.base.Policy`: ``seed(seed)`` is called before
            the env's reset, ``reset()`` after it, then ``act(observation)`` every step.
        episode_index: index into the env's split.
        seed: the reset seed (default :func:`episode_seed` of the index).
    """
    seed = episode_seed(episode_index) if seed is None else seed
    policy.seed(seed)
    observation, info = env.reset(seed=seed, options={"episode_index": episode_index})
    policy.reset()
    yield Step(0, observation, info)
    index = 0
    while True:
        action = policy.act(observation)
        next_observation, reward, terminated, truncated, info = env.step(action)
        index += 1
        yield Step(
            index,
            next_observation,
            info,
            action,
            observation,
            float(reward),
            bool(terminated),
            bool(truncated),
        )
        if terminated or truncated:
            return
        observation = next_observation


@dataclass(frozen=True)
class Capture:
    """What a local evaluation keeps of its first episodes besides the records.

    Attributes:
        video_dir: an mp4 of ``env.render()`` per episode (``render_mode="rgb_array"``).
        video_episodes: episodes whose index in the split is below this are filmed.
        record_dir: a Rerun recording per episode (:mod:`objnav_env.evaluation.recording`).
        record_episodes: episodes whose index is below this are recorded.
        map_every: recordings log the map layers every this many steps.
    """

    video_dir: Path | None = None
    video_episodes: int = 3
    record_dir: Path | None = None
    record_episodes: int = 3
    map_every: int = 5

    def __post_init__(self) -> None:
        for name in ("video_episodes", "record_episodes", "map_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"Capture.{name} must be >= 1, got {getattr(self, name)}")

    def video(self, index: int) -> Path | None:
        """The mp4 of episode ``index``, or None where it is not filmed."""
        if self.video_dir is None or index >= self.video_episodes:
            return None
        return Path(self.video_dir) / f"episode_{int(index):04d}.mp4"

    def recording(self, index: int) -> Path | None:
        """The ``.rrd`` of episode ``index``, or None where it is not recorded."""
        if self.record_dir is None or index >= self.record_episodes:
            return None
        return Path(self.record_dir) / f"episode_{int(index):04d}.rrd"


def run_episode(
    env: gym.Env, policy: Policy, episode_index: int, capture: Capture | None = None
) -> dict[str, Any]:
    """Run one episode by index to its end; returns :func:`episode_record`, plus the
    policy's ``episode_summary()`` where it has one.

    Args:
        env: an ObjNav env (wrappers allowed).
        policy: has ``reset()`` and ``act(observation)``.
        episode_index: index into the env's split.
        capture: film (needs ``render_mode="rgb_array"``) or record the episode.
    """
    video = capture.video(episode_index) if capture is not None else None
    recording = capture.recording(episode_index) if capture is not None else None
    recorder = None
    frames = []
    for step in rollout(env, policy, episode_index):  # noqa: B007 - the last step is read below
        if video is not None:
            frames.append(env.render())
        if recording is not None:
            if step.index == 0:
                from objnav_env.evaluation.recording import EpisodeRecorder

                recorder = EpisodeRecorder(recording, env, map_every=capture.map_every)
            recorder.log_env_step(step.info)
    if video is not None:
        write_video(frames, video)
    record = episode_record(step.info)
    record.update(
        policy.episode_summary()
    )  # what the policy knows of the episode (e.g. verified candidates)
    if recorder is not None:
        recorder.close({env.unwrapped.main_method.key: record})
    return record


def run_episodes(
    env: gym.Env,
    policy: Policy,
    indices: Sequence[int],
    description: str,
    progress: bool = True,
    capture: Capture | None = None,
    on_record: Callable[[int, dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """:func:`run_episode` for each episode index, with a progress bar showing the running SR;
    ``capture`` films or records the first episodes. ``on_record(index, record)`` is called
    as each episode ends (e.g. to log it)."""
    records: list[dict[str, Any]] = []
    bar = tqdm(indices, desc=description, disable=not progress)
    for index in bar:
        records.append(run_episode(env, policy, index, capture))
        if on_record is not None:
            on_record(int(index), records[-1])
        bar.set_postfix(SR=f"{100 * np.mean([r['success'] for r in records]):.1f}%")
    return records


def write_video(frames: Sequence[np.ndarray | None], path: Path, fps: int = 4) -> None:
    """Write RGB frames (H, W, 3) uint8 as an mp4 file (None entries are skipped)."""
    images = [f for f in frames if f is not None]
    if not images:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    height, width = images[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (width, height))
    for image in images:
        writer.write(np.ascontiguousarray(image[:, :, ::-1]))
    writer.release()


def spread(count: int, total: int, offset: float = 0.0) -> list[int]:
    """``count`` episode indices spread evenly over ``total`` (so over many scenes)."""
    if not 1 <= count <= total:
        raise ValueError(f"need 1 <= count <= {total}, got {count}")
    return sorted({int((i + offset) * total / count) % total for i in range(count)})
