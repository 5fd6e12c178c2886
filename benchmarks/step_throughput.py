"""Env step cost against the raw render: ``python benchmarks/step_throughput.py``.

Prints, measured in one run on one shipped val scene at the env's default settings:
the raw pybullet ``getCameraImage`` time for the env's camera (the reference), the
``env.step`` time with ground-truth perception, their ratio, and env steps per second.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import objnav_env  # noqa: F401  (registers the IDs)


def raw_render_seconds(env, poses: list[tuple[float, float, float]]) -> float:
    """Mean seconds of one bare getCameraImage call with the env's camera, scene and light,
    at the given robot poses (the ones the stepping visited, so both see the same views)."""
    sim = env.unwrapped.sim
    views = [sim.view_matrix(*pose) for pose in poses]
    started = time.perf_counter()
    for view in views:
        sim.raw_render(view)
    return (time.perf_counter() - started) / len(views)


def step_seconds(env, steps: int, seed: int) -> tuple[float, list[tuple[float, float, float]]]:
    """Mean seconds per env.step under random actions, and the poses rendered."""
    env.action_space.seed(seed)
    poses = []
    started = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        poses.append(info["pose"])
        if terminated or truncated:
            env.reset(options={"episode_index": 0})
    return (time.perf_counter() - started) / steps, poses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="ObjNav-v0")
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    env = gym.make(f"objnav_env:{args.env_id}", split="val")
    env.reset(seed=0, options={"episode_index": 0})
    step, poses = step_seconds(env, args.steps, seed=0)
    raw = raw_render_seconds(env, poses)
    camera = env.unwrapped.config.camera
    print(f"env {args.env_id}, camera {camera.width}x{camera.height}, scene {env.unwrapped.assets.scene.name}")
    print(f"{'measure':38s} {'ms':>8s} {'ratio':>7s}")
    print(f"{'raw getCameraImage (reference)':38s} {raw * 1e3:8.2f} {1.0:7.2f}")
    print(f"{'env.step, gt perception':38s} {step * 1e3:8.2f} {step / raw:7.2f}")
    print(f"env steps per second (1 env, 1 core): {1.0 / step:.1f}")
    env.close()


if __name__ == "__main__":
    main()
