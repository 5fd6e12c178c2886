"""Labelled frame datasets for training and calibrating perception models.

``python -m objnav_env.pipelines.render_frames --out data/frames`` renders three sets:

- ``train``: train scenes, half random poses, half frames along shortest-path expert
  trajectories of train episodes;
- ``calib``: apartments generated from a seed range that no split uses (so no policy
  trains or evaluates there), random poses and expert trajectories;
- ``test``: val scenes, the same mix.

Each set is one ``<name>.npz`` with ``rgb`` (N, H, W, 3) uint8, ``depth`` (N, H, W)
uint16 millimetres (0 = invalid) and ``semantic`` (N, H, W) uint8 category indices.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.evaluation.rollout import rollout
from objnav_env.pipelines.build_dataset import BuildConfig, build_dataset

#: Generator seeds of the calibration apartments (disjoint from every split's seeds).
CALIBRATION_SEED_BASE = 400_000


@dataclass(frozen=True)
class FrameSet:
    """Frames of one set, as arrays (see the module docstring for the layout)."""

    rgb: np.ndarray
    depth: np.ndarray
    semantic: np.ndarray

    def __len__(self) -> int:
        return len(self.rgb)

    @property
    def depth_metres(self) -> np.ndarray:
        return self.depth.astype(np.float32) / 1000.0

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, rgb=self.rgb, depth=self.depth, semantic=self.semantic)

    @classmethod
    def load(cls, path: str | Path) -> FrameSet:
        """Load a frame set; a missing or corrupt file raises ``FileNotFoundError`` /
        ``ValueError`` naming it and the command that makes it."""
        path = Path(path)
        hint = "make it with `python -m objnav_env.pipelines.render_frames --out " + str(path.parent) + "`"
        if not path.exists():
            raise FileNotFoundError(f"{path}: frame set not found; {hint}")
        try:
            with np.load(path) as data:
                return cls(data["rgb"], data["depth"], data["semantic"])
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"{path}: corrupt frame set ({error}); {hint}") from None


def _collect(env, episode_indices: list[int], random_frames: int, rng: np.random.Generator, bar) -> list:
    """Frames along expert trajectories of the given episodes, plus random-pose frames."""
    base = env.unwrapped
    policy = POLICIES.build("shortest_path", env=env)
    frames = []
    for index in episode_indices:
        for _ in rollout(env, policy, index):
            frames.append(base.last_frame)
            bar.update(1)
    # Random poses, scene by scene (switching scenes costs a rebuild).
    first_episode = {}
    for index, episode in enumerate(base.episodes.episodes):
        first_episode.setdefault(episode.scene, index)
    scenes = sorted(first_episode)
    per_scene = np.diff(np.linspace(0, random_frames, len(scenes) + 1).round().astype(int))
    for scene, count in zip(scenes, per_scene):
        env.reset(options={"episode_index": first_episode[scene]})
        grid = base.assets.grid
        cells = np.argwhere(grid.free)
        for _ in range(count):
            x, y = grid.cell_to_world(cells[rng.integers(len(cells))])
            frames.append(base.sim.render(float(x), float(y), float(rng.uniform(-np.pi, np.pi))))
            bar.update(1)
    return frames


def _to_set(frames: list) -> FrameSet:
    return FrameSet(
        rgb=np.stack([f.rgb for f in frames]),
        depth=np.stack([np.round(f.depth * 1000).astype(np.uint16) for f in frames]),
        semantic=np.stack([f.semantic for f in frames]),
    )


def render_set(split: str, dataset_dir: str | None, trajectory_episodes: int, random_frames: int, seed: int, resolution: tuple[int, int]) -> FrameSet:
    """Render one frame set from a dataset split (expert trajectories + random poses)."""
    width, height = resolution
    env = gym.make("objnav_env:ObjNav-v0", split=split, dataset_dir=dataset_dir, width=width, height=height)
    rng = np.random.default_rng(seed)
    count = len(env.unwrapped.episodes.episodes)
    indices = sorted(rng.choice(count, size=min(trajectory_episodes, count), replace=False).tolist())
    with tqdm(desc=f"rendering {split} frames", unit="frame", mininterval=5.0) as bar:
        frames = _collect(env, indices, random_frames, rng, bar)
    env.close()
    return _to_set(frames)


def build_calibration_scenes(out: Path, scenes: int, episodes: int) -> Path:
    """Generate the calibration apartments as a dataset folder (split name ``test`` inside it)."""
    folder = out / "calibration_scenes"
    config = BuildConfig(scenes={"test": scenes}, episodes={"test": episodes})
    build_dataset(folder, config, seed_base={"test": CALIBRATION_SEED_BASE})
    return folder


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Render labelled frame sets for perception training.")
    parser.add_argument("--out", type=Path, default=Path("data/frames"))
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--height", type=int, default=120)
    parser.add_argument("--train-episodes", type=int, default=150, help="expert trajectories in train scenes")
    parser.add_argument("--train-random", type=int, default=3000, help="random-pose frames in train scenes")
    parser.add_argument("--calib-episodes", type=int, default=40)
    parser.add_argument("--calib-random", type=int, default=800)
    parser.add_argument("--test-episodes", type=int, default=40)
    parser.add_argument("--test-random", type=int, default=800)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    resolution = (args.width, args.height)
    started = time.perf_counter()
    calibration = build_calibration_scenes(args.out, scenes=10, episodes=100)
    summary = {"command": "python -m objnav_env.pipelines.render_frames " + " ".join(argv or []), "sets": {}}
    plan = {
        "train": ("train", None, args.train_episodes, args.train_random),
        "calib": ("test", str(calibration), args.calib_episodes, args.calib_random),
        "test": ("val", None, args.test_episodes, args.test_random),
    }
    for name, (split, root, episodes, random_frames) in plan.items():
        frames = render_set(split, root, episodes, random_frames, args.seed, resolution)
        frames.save(args.out / f"{name}.npz")
        summary["sets"][name] = {"frames": len(frames), "source_split": split if root is None else "calibration scenes"}
    summary["seconds"] = round(time.perf_counter() - started, 1)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
