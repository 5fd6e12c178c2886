"""Env step cost against the raw render: ``python benchmarks/step_throughput.py``.

Prints, measured in one run on one shipped val scene at the env's default settings:
the raw pybullet ``getCameraImage`` time for the env's camera (the reference), the
``env.step`` time with ground-truth perception, their ratio, and env steps per second.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import pybullet

import objnav_env  # noqa: F401  (registers the IDs)
from objnav_env.sim.simulator import RENDERERS


def raw_render_seconds(env, repeats: int) -> float:
    """Mean seconds of one bare getCameraImage call with the env's camera and scene."""
    sim = env.unwrapped.sim
    pose = env.unwrapped.pose
    client = sim.client
    camera = sim.camera
    eye = np.array([pose.x, pose.y, camera.mount_height])
    pitch = np.deg2rad(camera.pitch_deg)
    forward = np.array([np.cos(pose.yaw) * np.cos(pitch), np.sin(pose.yaw) * np.cos(pitch), np.sin(pitch)])
    view = client.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), [0, 0, 1])
    projection = sim._projection
    started = time.perf_counter()
    for _ in range(repeats):
        client.getCameraImage(camera.width, camera.height, view, projection, renderer=RENDERERS[sim.renderer])
    return (time.perf_counter() - started) / repeats


def step_seconds(env, steps: int, seed: int) -> float:
    env.action_space.seed(seed)
    started = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset(options={"episode_index": 0})
    return (time.perf_counter() - started) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="ObjNav-v0")
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    env = gym.make(f"objnav_env:{args.env_id}", split="val")
    env.reset(seed=0, options={"episode_index": 0})
    pybullet_version = pybullet.getAPIVersion()
    raw = raw_render_seconds(env, args.steps)
    step = step_seconds(env, args.steps, seed=0)
    camera = env.unwrapped.config.camera
    print(f"env {args.env_id}, camera {camera.width}x{camera.height}, scene {env.unwrapped.assets.scene.name}, pybullet API {pybullet_version}")
    print(f"{'measure':38s} {'ms':>8s} {'ratio':>7s}")
    print(f"{'raw getCameraImage (reference)':38s} {raw * 1e3:8.2f} {1.0:7.2f}")
    print(f"{'env.step, gt perception':38s} {step * 1e3:8.2f} {step / raw:7.2f}")
    print(f"env steps per second (1 env, 1 core): {1.0 / step:.1f}")
    env.close()


if __name__ == "__main__":
    main()
