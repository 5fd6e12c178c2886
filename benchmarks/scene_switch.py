"""What entering another apartment costs: its assets, and a reset into it, beside a reset within one.

``python benchmarks/scene_switch.py`` builds the assets (meshes, navigation grid, goal geometry:
``build_assets``) of the first training apartments and times a reset of ``ObjNav-v0`` into
another apartment each time (``scene_repeat`` 1, so the scene is loaded into pybullet and the
GL renderer too) and a reset that stays in the apartment it is in, all in one run, and prints
milliseconds and their ratio. ``--apartments`` sets how many; ``--quick`` uses 2 (a smoke
test).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import objnav_env  # noqa: F401  (registers the env IDs)
from objnav_env.scene.dataset.library import build_assets, split_dir
from objnav_env.scene.io.scenes import load_scene


def _ms_per_call(calls: int, run) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        run()
    return 1000.0 * (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--apartments", type=int, default=20, help="apartments timed (≥ 2)")
    parser.add_argument("--quick", action="store_true", help="2 apartments")
    args = parser.parse_args()
    count = 2 if args.quick else args.apartments
    if count < 2:
        parser.error("--apartments must be at least 2")
    paths = sorted(p for p in split_dir("train").glob("*.json") if p.name != "episodes.json")
    scenes = iter([load_scene(p) for p in paths[:count]])
    build_assets(load_scene(paths[-1]))  # imports and first-call caches, untimed
    assets_ms = _ms_per_call(count, lambda: build_assets(next(scenes)))

    env = gym.make("ObjNav-v0", split="train", scene_repeat=1)
    _, info = env.reset(seed=0)
    by_scene = env.unwrapped.episodes.indices_by_scene
    names = [name for name in by_scene if name != info["scene"]][:count]
    switches = iter(names)
    switch_ms = _ms_per_call(
        count, lambda: env.reset(options={"episode_index": by_scene[next(switches)][0]})
    )
    same = by_scene[names[-1]]  # the apartment the env is in now
    same_ms = _ms_per_call(
        count, lambda: env.reset(options={"episode_index": same[len(same) // 2]})
    )
    env.close()
    print(f"build_assets, {count} training apartments: {assets_ms:.1f} ms per apartment")
    print(f"reset into another apartment: {switch_ms:.1f} ms")
    print(f"reset within the same apartment: {same_ms:.1f} ms")
    print(f"another apartment / same apartment: {switch_ms / same_ms:.1f}")


if __name__ == "__main__":
    main()
