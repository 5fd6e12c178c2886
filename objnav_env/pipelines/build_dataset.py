"""Build the scene + episode dataset: ``python -m objnav_env.pipelines.build_dataset --out scenes``.

``--import FILE ...`` instead turns your own scenes into an episode split.

For every split, apartments are generated from fixed seed ranges, saved as scene
JSON, and their goals (target instances with view points) and episodes (start
pose, target, geodesic distance) are written to ``<split>/episodes.json``. Every
episode is solvable by construction: its start has a finite geodesic distance to
a view point.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.core.limits import UnsafeInputError
from objnav_env.pipelines._parser import CommandParser
from objnav_env.scene.dataset.episodes import Episode, EpisodeSet, Goal, save_episodes
from objnav_env.scene.dataset.fields import goal_distance_field
from objnav_env.scene.dataset.library import SPLITS, build_assets, split_dir
from objnav_env.scene.generation.domain import DomainShift
from objnav_env.scene.generation.generator import generate_apartment
from objnav_env.scene.io.scenes import load_scene, save_scene
from objnav_env.scene.navigation.goals import distance_to_footprint, view_points
from objnav_env.scene.spec import Scene, SceneError
from objnav_env.sim.simulator import Simulator
from objnav_env.task.objectnav import TaskConfig

#: First generator seed of each split; scene i of a split uses SEED_BASE[split] + i.
SEED_BASE = {"train": 100_000, "val": 200_000, "test": 300_000}


@dataclass(frozen=True)
class BuildConfig:
    """Dataset sizes and episode sampling rules.

    Attributes:
        scenes: number of apartments per split.
        episodes: number of episodes per split.
        min_geodesic: shortest allowed start-to-goal geodesic distance, metres.
        max_geodesic: longest allowed, metres.
        view_point_stride: view points lie on a lattice of this many nav cells.
        eye_height: camera height used for visibility, metres.
        domain: appearance domain of the generated apartments (default: the target domain;
            perception's source-domain training scenes use a shift, see
            :mod:`objnav_env.scene.generation.domain`).
    """

    scenes: dict[str, int]
    episodes: dict[str, int]
    min_geodesic: float = 1.5
    max_geodesic: float = 30.0
    view_point_stride: int = 2
    eye_height: float = 0.88
    domain: DomainShift = DomainShift()


def _scene_name(split: str, index: int) -> str:
    return f"{split}_{index:03d}"


def scene_episodes(
    scene: Scene, episode_count: int, seed: int, config: BuildConfig
) -> tuple[dict[str, tuple[Goal, ...]], list[Episode]]:
    """The goals (target instances with view points) and sampled episodes of one scene.

    Args:
        scene: any scene (generated or loaded from the user's files).
        episode_count: how many episodes to sample (fewer if the scene has no reachable goals).
        seed: seed of the episode sampling.
        config: sampling rules.
    """
    assets = build_assets(scene)
    simulator = Simulator()
    simulator.load(assets.parts, scene.lighting)
    grid = assets.grid
    success_distance = TaskConfig().success_distance
    goals: dict[str, tuple[Goal, ...]] = {}
    for category in TARGET_CATEGORIES:
        found = []
        for obj in scene.objects_of(category):
            footprint = assets.footprints.get(obj.instance_id)
            if footprint is None or not len(footprint):
                continue
            points = view_points(
                grid,
                footprint,
                assets.visibility_targets[obj.instance_id],
                obj.instance_id,
                simulator.first_hit_instances,
                config.eye_height,
                success_distance - 0.1,
                config.view_point_stride,
            )
            if len(points):
                centre = (obj.position[0], obj.position[1], obj.position[2] + obj.size[2] / 2)
                found.append(
                    Goal(obj.instance_id, category, centre, tuple(map(tuple, np.round(points, 2))))
                )
        if found:
            goals[category] = tuple(found)
    simulator.close()
    rng = np.random.default_rng([seed, 7])
    episodes: list[Episode] = []
    fields = {c: goal_distance_field(grid, g) for c, g in goals.items()}
    start_cells = np.argwhere(grid.navigable)
    attempts = 0
    while (
        len(episodes) < episode_count
        and goals
        and len(start_cells)
        and attempts < 200 * max(episode_count, 1)
    ):
        attempts += 1
        category = str(rng.choice(sorted(goals)))
        row, col = start_cells[rng.integers(len(start_cells))]
        distance = float(fields[category][row, col])
        if not (config.min_geodesic <= distance <= config.max_geodesic):
            continue
        xy = grid.cell_to_world(np.array([row, col]))
        if any(
            distance_to_footprint(grid, assets.footprints[g.instance_id], xy)
            <= success_distance + 0.5
            for g in goals[category]
        ):
            continue
        points = np.concatenate([np.asarray(g.view_points) for g in goals[category]])
        episodes.append(
            Episode(
                episode_id=f"{scene.name}_{len(episodes):03d}",
                scene=scene.name,
                start_position=(round(float(xy[0]), 3), round(float(xy[1]), 3)),
                start_yaw=round(float(rng.uniform(-np.pi, np.pi)), 4),
                target=category,
                goal_ids=tuple(g.instance_id for g in goals[category]),
                geodesic_distance=round(distance, 3),
                euclidean_distance=round(float(np.min(np.hypot(*(points - xy).T))), 3),
            )
        )
    return goals, episodes


def build_scene(
    args: tuple[str, int, int, int, str, BuildConfig],
) -> tuple[str, dict[str, tuple[Goal, ...]], list[Episode], float]:
    """Generate one apartment, save it, and sample its goals and episodes (a pool task)."""
    split, index, seed, episode_count, out, config = args
    name = _scene_name(split, index)
    started = time.perf_counter()
    scene = config.domain.apply(generate_apartment(seed, name=name))
    generate_seconds = time.perf_counter() - started
    save_scene(scene, Path(out) / split / f"{name}.json")
    goals, episodes = scene_episodes(scene, episode_count, seed, config)
    return name, goals, episodes, generate_seconds


def import_scenes(
    paths: list[Path], out: Path, split: str, episodes_per_scene: int, config: BuildConfig
) -> EpisodeSet:
    """Turn the user's own scenes (any file :func:`~objnav_env.scene.io.scenes.load_scene` reads)
    into a dataset split at ``out/<split>`` that the env can use (``dataset_dir=out``)."""
    folder = split_dir(split, out)
    folder.mkdir(parents=True, exist_ok=True)
    goals, episodes = {}, []
    for index, path in enumerate(tqdm(paths, desc=f"importing into {split}")):
        scene = load_scene(path)
        save_scene(scene, folder / f"{scene.name}.json")
        scene = load_scene(folder / f"{scene.name}.json")
        goals[scene.name], scene_list = scene_episodes(scene, episodes_per_scene, index, config)
        if not scene_list:
            raise SceneError(
                "no target category of this scene is reachable: no episodes", path=path
            )
        episodes.extend(scene_list)
    episode_set = EpisodeSet(split, goals, tuple(episodes))
    save_episodes(episode_set, folder / "episodes.json")
    return episode_set


def build_dataset(
    out: Path, config: BuildConfig, workers: int = 2, seed_base: dict[str, int] | None = None
) -> dict:
    """Build every split into ``out``; returns a summary (also written to ``out/summary.json``).

    Args:
        out: dataset folder.
        config: sizes and sampling rules.
        workers: processes.
        seed_base: first generator seed per split (default :data:`SEED_BASE`).
    """
    seed_base = SEED_BASE if seed_base is None else seed_base
    summary: dict = {"splits": {}, "seed_base": seed_base}
    for split in SPLITS:
        count = config.scenes.get(split, 0)
        if count == 0:
            continue
        (out / split).mkdir(parents=True, exist_ok=True)
        per_scene = np.diff(
            np.linspace(0, config.episodes.get(split, 0), count + 1).round().astype(int)
        )
        tasks = [
            (split, i, seed_base[split] + i, int(per_scene[i]), str(out), config)
            for i in range(count)
        ]
        goals, episodes, seconds = {}, [], []
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            for name, scene_goals, scene_episodes, generate_seconds in tqdm(
                pool.imap(build_scene, tasks), total=count, desc=f"building {split}"
            ):
                goals[name] = scene_goals
                episodes.extend(scene_episodes)
                seconds.append(generate_seconds)
        save_episodes(EpisodeSet(split, goals, tuple(episodes)), out / split / "episodes.json")
        summary["splits"][split] = {
            "scenes": count,
            "episodes": len(episodes),
            "mean_generate_seconds": round(float(np.mean(seconds)), 3),
            "targets": {c: sum(e.target == c for e in episodes) for c in TARGET_CATEGORIES},
        }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.splitlines()[0])
    # No default: `--out scenes` replaces the shipped dataset, which no command does unasked.
    parser.add_argument(
        "--out", type=Path, required=True, help="dataset folder (`scenes` is the shipped one)"
    )
    for split, scenes, episodes in (("train", 60, 1200), ("val", 15, 300), ("test", 15, 300)):
        parser.add_argument(
            f"--{split}-scenes",
            type=int,
            default=scenes,
            help=f"apartments in {split} (default {scenes})",
        )
        parser.add_argument(
            f"--{split}-episodes",
            type=int,
            default=episodes,
            help=f"episodes in {split} (default {episodes})",
        )
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument(
        "--import",
        dest="imports",
        nargs="+",
        type=Path,
        metavar="FILE",
        help="instead of generating, import these scene files (scene JSON, mesh manifest or glb) into --split",
    )
    parser.add_argument(
        "--split", default="val", choices=SPLITS, help="split to import into (with --import)"
    )
    parser.add_argument(
        "--episodes-per-scene",
        type=int,
        default=20,
        help="episodes per imported scene (default 20)",
    )
    args = parser.parse_args(argv)
    config = BuildConfig(
        scenes={s: getattr(args, f"{s}_scenes") for s in SPLITS},
        episodes={s: getattr(args, f"{s}_episodes") for s in SPLITS},
    )
    if args.imports:
        missing = [str(path) for path in args.imports if not path.is_file()]
        if missing:
            parser.error(f"--import: no such file(s): {', '.join(missing)}")
        try:
            imported = import_scenes(
                args.imports, args.out, args.split, args.episodes_per_scene, config
            )
        except (SceneError, UnsafeInputError) as error:  # names the file and the field (or cap)
            parser.error(f"--import: {error}")
        print(
            f"wrote {len(imported.episodes)} episodes of {len(imported.goals)} scenes to {args.out / args.split}"
        )
        print(
            f"use them with gymnasium.make('objnav_env:ObjNav-v0', split={args.split!r}, dataset_dir={str(args.out)!r})"
        )
        return
    summary = build_dataset(args.out, config, args.workers)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
