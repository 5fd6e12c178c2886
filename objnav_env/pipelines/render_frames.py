"""Labelled frame datasets for training and calibrating perception models.

``python -m objnav_env.pipelines.render_frames --out data/frames`` renders three sets:

- ``train``: the **source domain** (``--shift``, default 1: the paper's regime, perception
  trained on other data than it is deployed on): apartments from a seed range no split
  uses, moved into the source domain by :class:`~objnav_env.scene.generation.domain.DomainShift`
  (palette, textures, lighting, furniture shapes) and rendered through a shifted camera
  (exposure, gamma, sensor noise); half random poses, half frames along shortest-path expert
  trajectories. ``--shift 0`` renders the train split itself (the in-domain regime);
- ``calib``: apartments generated from a seed range that no split uses (so no policy
  trains or evaluates there), random poses and expert trajectories;
- ``test``: val scenes, the same mix.

Each set is one ``<name>.npz`` with ``rgb`` (N, H, W, 3) uint8, ``depth`` (N, H, W)
uint16 millimetres (0 = invalid) and ``semantic`` (N, H, W) uint8 category indices.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.evaluation.rollout import rollout
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.build_dataset import BuildConfig, build_dataset
from objnav_env.scene.generation.domain import DomainShift
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.gl_renderer import resolve_renderer

#: Generator seeds of the calibration apartments (disjoint from every split's seeds).
CALIBRATION_SEED_BASE = 400_000
#: Generator seeds of the source-domain training apartments (disjoint from all others).
SOURCE_SEED_BASE = 500_000


def shift_camera(
    rgb: np.ndarray,
    depth: np.ndarray,
    strength: float,
    rng: np.random.Generator,
    camera: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One frame through the source domain's camera: exposure gain (up to ±0.6 stops at
    strength 1), gamma, Gaussian sensor noise on RGB, multiplicative noise on depth.

    Args:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 metres, 0 = invalid (stays 0).
        strength: the shift's strength (0: unchanged, no draws).
        rng: draws the frame's camera.
        camera: fixed (exposure, gamma) draws in [-1, 1] in place of the frame's own
            (``DomainShift.camera`` of a systematic shift); the draws are still taken, so
            the noise after them is the same.
    """
    if strength <= 0.0:
        return rgb, depth
    exposure, contrast = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)
    if camera is not None:
        exposure, contrast = camera
    gain = 2.0 ** (0.6 * strength * exposure)
    gamma = 1.0 + 0.25 * strength * contrast
    image = np.clip((rgb.astype(np.float32) / 255.0 * gain), 0.0, 1.0) ** gamma
    image = image + rng.normal(0.0, 0.02 * strength, image.shape)
    shifted_rgb = np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)
    scale = 1.0 + 0.03 * strength * rng.uniform(-1.0, 1.0)
    noise = 1.0 + rng.normal(0.0, 0.01 * strength, depth.shape)
    shifted_depth = np.where(depth > 0, depth * scale * noise, 0.0).astype(np.float32)
    return shifted_rgb, shifted_depth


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
        hint = (
            "make it with `python -m objnav_env.pipelines.render_frames --out "
            + str(path.parent)
            + "`"
        )
        if not path.exists():
            raise FileNotFoundError(f"{path}: frame set not found; {hint}")
        try:
            with np.load(path) as data:
                return cls(data["rgb"], data["depth"], data["semantic"])
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"{path}: corrupt frame set ({error}); {hint}") from None


def _collect(
    env, episode_indices: list[int], random_frames: int, rng: np.random.Generator, bar
) -> list:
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


def _to_set(frames: list, shift: DomainShift = DomainShift()) -> FrameSet:
    rng = shift.rng(3)
    pairs = [shift_camera(f.rgb, f.depth, shift.strength, rng, shift.camera) for f in frames]
    return FrameSet(
        rgb=np.stack([rgb for rgb, _ in pairs]),
        depth=np.stack([np.round(depth * 1000).astype(np.uint16) for _, depth in pairs]),
        semantic=np.stack([f.semantic for f in frames]),
    )


def render_set(
    split: str,
    dataset_dir: str | None,
    trajectory_episodes: int,
    random_frames: int,
    seed: int,
    resolution: tuple[int, int],
    shift: DomainShift = DomainShift(),
    renderer: str = "auto",
    cameras: Sequence[Mapping[str, float]] = ({},),
) -> FrameSet:
    """Render one frame set from a dataset split (expert trajectories + random poses),
    through the camera of ``shift``'s domain (its scenes must already be in that domain).

    The poses depend on ``seed`` only, so two renderers draw the same poses.

    Args:
        cameras: the sensors that take the set, each a dict of
            :class:`~objnav_env.sim.camera.CameraConfig` options (``hfov_deg`` degrees,
            ``mount_height`` metres, ``pitch_deg`` degrees; ``{}``: the env's camera). With
            several, the expert episodes are dealt out in contiguous runs (each sensor takes
            its own apartments, as each of SUN RGB-D's sensors took its own buildings) and the
            random poses evenly, every sensor spreading its share over all apartments.
    """
    if not cameras:
        raise ValueError("render_set needs at least one camera ({} is the env's own)")
    width, height = resolution

    def make_env(camera: Mapping[str, float]) -> gym.Env:
        return gym.make(
            "objnav_env:ObjNav-v0",
            split=split,
            dataset_dir=dataset_dir,
            width=width,
            height=height,
            renderer=renderer,
            **({"camera": dict(camera)} if camera else {}),
        )

    rng = np.random.default_rng(seed)
    env = make_env(cameras[0])
    count = len(env.unwrapped.episodes.episodes)
    indices = sorted(
        rng.choice(count, size=min(trajectory_episodes, count), replace=False).tolist()
    )
    episode_runs = np.array_split(np.asarray(indices, dtype=int), len(cameras))
    random_counts = [len(part) for part in np.array_split(np.arange(random_frames), len(cameras))]
    frames: list = []
    with tqdm(desc=f"rendering {split} frames", unit="frame", mininterval=5.0) as bar:
        for number, camera in enumerate(cameras):
            if number > 0:
                env = make_env(camera)
            frames += _collect(env, episode_runs[number].tolist(), random_counts[number], rng, bar)
            env.close()
    return _to_set(frames, shift)


def parse_camera(text: str) -> dict[str, float]:
    """A source sensor from ``HFOV[:HEIGHT[:PITCH]]`` (degrees, metres, degrees; e.g.
    ``58:1.2:-10``), checked by :class:`~objnav_env.sim.camera.CameraConfig`.

    Raises:
        ValueError: a malformed spec or an option out of its range.
    """
    parts = text.split(":")
    if not 1 <= len(parts) <= 3:
        raise ValueError(f"camera {text!r}: expected HFOV[:HEIGHT[:PITCH]], e.g. 58:1.2:-10")
    try:
        values = [float(part) for part in parts]
    except ValueError:
        raise ValueError(
            f"camera {text!r}: expected numbers HFOV[:HEIGHT[:PITCH]], e.g. 58:1.2:-10"
        ) from None
    options = dict(zip(("hfov_deg", "mount_height", "pitch_deg"), values))
    CameraConfig(**options)
    return options


def build_calibration_scenes(out: Path, scenes: int, episodes: int) -> Path:
    """Generate the calibration apartments as a dataset folder (split name ``test`` inside it)."""
    folder = out / "calibration_scenes"
    config = BuildConfig(scenes={"test": scenes}, episodes={"test": episodes})
    build_dataset(folder, config, seed_base={"test": CALIBRATION_SEED_BASE})
    return folder


def build_source_scenes(out: Path, scenes: int, episodes: int, shift: DomainShift) -> Path:
    """Generate the source-domain training apartments as a dataset folder (split ``train``)."""
    folder = out / "source_scenes"
    config = BuildConfig(scenes={"train": scenes}, episodes={"train": episodes}, domain=shift)
    build_dataset(folder, config, seed_base={"train": SOURCE_SEED_BASE})
    return folder


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description="Render labelled frame sets for perception training.")
    parser.add_argument("--out", type=Path, default=Path("data/frames"))
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--height", type=int, default=120)
    parser.add_argument(
        "--train-episodes", type=int, default=150, help="expert trajectories in train scenes"
    )
    parser.add_argument(
        "--train-random", type=int, default=3000, help="random-pose frames in train scenes"
    )
    parser.add_argument("--calib-episodes", type=int, default=40)
    parser.add_argument("--calib-random", type=int, default=800)
    parser.add_argument("--test-episodes", type=int, default=40)
    parser.add_argument("--test-random", type=int, default=800)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--renderer", default="auto", help="auto (gl where it works, else tiny), gl or tiny"
    )
    parser.add_argument(
        "--shift",
        type=float,
        default=1.0,
        help="source-domain strength of the train set (0: in-domain)",
    )
    parser.add_argument(
        "--shift-seed", type=int, default=0, help="seed of the domain shift's own choices"
    )
    parser.add_argument(
        "--source-scenes", type=int, default=60, help="source-domain apartments (with --shift > 0)"
    )
    cameras = parser.add_mutually_exclusive_group()
    cameras.add_argument(
        "--source-hfov",
        type=float,
        default=None,
        help="horizontal field of view of the train set's camera, degrees (default: the env's"
        " 79; e.g. 58 for a Kinect-like source camera, so objects are larger than in the target)",
    )
    cameras.add_argument(
        "--source-cameras",
        default=None,
        help="the train set's sensors, comma-separated HFOV[:HEIGHT[:PITCH]] (degrees, metres,"
        " degrees), e.g. 57:1.2:-20,70:1.4:-25; each takes its own share of the frames",
    )
    parser.add_argument(
        "--systematic",
        action="store_true",
        help="one hue direction and one camera for the whole source domain (see DomainShift)",
    )
    args = parser.parse_args(argv)
    try:
        shift = DomainShift(args.shift, args.shift_seed, args.systematic)
        if args.source_cameras is not None:
            source_cameras = tuple(parse_camera(t) for t in args.source_cameras.split(","))
        elif args.source_hfov is not None:
            source_cameras = (parse_camera(str(args.source_hfov)),)
        else:
            source_cameras = ({},)
    except ValueError as error:
        parser.error(str(error))
    resolution = (args.width, args.height)
    started = time.perf_counter()
    calibration = build_calibration_scenes(args.out, scenes=10, episodes=100)
    summary = {
        "command": "python -m objnav_env.pipelines.render_frames "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "sets": {},
    }
    source = (
        build_source_scenes(args.out, args.source_scenes, 3 * args.train_episodes, shift)
        if shift.active
        else None
    )
    plan = {
        "train": (
            "train",
            str(source) if source else None,
            args.train_episodes,
            args.train_random,
            shift,
            source_cameras,
        ),
        "calib": (
            "test",
            str(calibration),
            args.calib_episodes,
            args.calib_random,
            DomainShift(),
            ({},),
        ),
        "test": ("val", None, args.test_episodes, args.test_random, DomainShift(), ({},)),
    }
    summary["shift"] = {
        "strength": shift.strength,
        "seed": shift.seed,
        "systematic": shift.systematic,
    }
    summary["renderer"] = resolve_renderer(args.renderer)
    for name, (split, root, episodes, random_frames, domain, set_cameras) in plan.items():
        frames = render_set(
            split,
            root,
            episodes,
            random_frames,
            args.seed,
            resolution,
            domain,
            args.renderer,
            cameras=set_cameras,
        )
        frames.save(args.out / f"{name}.npz")
        origin = (
            "source-domain scenes"
            if root == str(source) and source
            else ("calibration scenes" if root else split)
        )
        summary["sets"][name] = {
            "frames": len(frames),
            "source_split": origin,
            "domain_strength": domain.strength,
        }
        if set_cameras != ({},):
            summary["sets"][name]["cameras"] = list(set_cameras)
    summary["seconds"] = round(time.perf_counter() - started, 1)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
