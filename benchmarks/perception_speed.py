"""Perception cost per frame against the render of the same frame.

``python benchmarks/perception_speed.py`` renders frames along a random drive in a
shipped val scene at the default resolution, then times each perception model on
exactly those frames. Prints milliseconds, the ratio to the render time and the ratio to
``seg_rgbd`` (the learned RGB-D network; a stand-in must cost no more than it).
``--quick`` times a few frames only (a smoke test; the same code paths).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import objnav_env  # noqa: F401
from objnav_env.perception import PERCEPTIONS

#: Frames of ``--quick``.
QUICK_FRAMES = 4


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument(
        "--models",
        nargs="+",
        default=[
            "gt",
            "noisy",
            "standin_emsanet",
            "standin_segformer",
            "seg_rgb",
            "seg_rgbd",
            "detector",
        ],
    )
    parser.add_argument(
        "--renderer", default="auto", help="the env's renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_FRAMES} frames (a smoke test)"
    )
    args = parser.parse_args()
    count = QUICK_FRAMES if args.quick else args.frames
    env = gym.make("objnav_env:ObjNav-v0", split="val", renderer=args.renderer)
    env.reset(seed=0, options={"episode_index": 0})
    env.action_space.seed(0)
    base = env.unwrapped
    poses, frames = [], []
    for _ in range(count):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        poses.append(info["pose"])
        if terminated or truncated:
            env.reset(options={"episode_index": 0})
    started = time.perf_counter()
    for pose in poses:
        frames.append(base.sim.render(*pose))
    render = (time.perf_counter() - started) / len(poses)
    camera = base.config.camera
    print(
        f"{len(frames)} frames at {camera.width}x{camera.height}, renderer {base.renderer}, "
        f"scene {base.assets.scene.name}"
    )
    print(f"{'model':18s} {'ms/frame':>9s} {'ratio to render':>16s}")
    print(f"{'render':18s} {render * 1e3:9.2f} {1.0:16.2f}")
    times = {}
    for name in args.models:
        try:
            model = PERCEPTIONS.build(name)
        except (FileNotFoundError, ValueError) as error:
            print(f"{name:18s} skipped: {error}")
            continue
        model.reset(np.random.default_rng(0))
        model(frames[0])  # warm-up
        started = time.perf_counter()
        for frame in frames:
            model(frame)
        seconds = (time.perf_counter() - started) / len(frames)
        times[name] = seconds
        print(f"{name:18s} {seconds * 1e3:9.2f} {seconds / render:16.2f}")
    if "seg_rgbd" in times:
        print(f"\n{'model':18s} {'ratio to seg_rgbd':>18s}")
        for name, seconds in times.items():
            print(f"{name:18s} {seconds / times['seg_rgbd']:18.2f}")
    env.close()


if __name__ == "__main__":
    main()
