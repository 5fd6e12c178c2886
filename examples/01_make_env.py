"""Make the env, look at its spaces, drive it with random actions, save what it renders.

python examples/01_make_env.py --steps 20 --out runs/examples/frame.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import gymnasium as gym

import objnav_env  # noqa: F401  (registers the IDs; "objnav_env:" in the ID does it too)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--out", type=Path, default=Path("runs/examples/frame.png"))
    args = parser.parse_args()

    env = gym.make("objnav_env:ObjNav-v0", split="val", render_mode="rgb_array")
    print("observation space:", env.observation_space)
    print("action space:", env.action_space, "(linear, angular), each in [-1, 1]")
    _, info = env.reset(seed=0)
    print(f"episode {info['episode_id']} in {info['scene']}: find a {info['target']}")
    for step in range(args.steps):  # noqa: B007 - the step count is printed below
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    print(
        f"after {step + 1} steps: distance to goal {info['distance_to_goal']:.2f} m, last reward {reward:+.3f}"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), env.render()[:, :, ::-1])  # camera | semantics | top-down map
    print(f"wrote {args.out}")
    env.close()


if __name__ == "__main__":
    main()
