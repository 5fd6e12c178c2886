"""Env step cost against the raw render: ``python benchmarks/step_throughput.py``.

Prints, measured in one run on one shipped val scene at the env's default settings:
the raw pybullet ``getCameraImage`` time of the whole scene for the env's camera (the
reference), the ``env.step`` time with ground-truth perception, their ratio, and env
steps per second. The timing is :func:`performance.interleaved_steps`, the one the full
table (``benchmarks/performance.py``) uses.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from performance import interleaved_steps, make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="ObjNav-v0")
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    env = make_env(env_id=args.env_id)
    step, raw = interleaved_steps({"env": env}, args.steps)["env"]
    camera = env.unwrapped.config.camera
    print(f"env {args.env_id}, camera {camera.width}x{camera.height}, scene {env.unwrapped.assets.scene.name}")
    print(f"{'measure':38s} {'ms':>8s} {'ratio':>7s}")
    print(f"{'raw getCameraImage (reference)':38s} {raw * 1e3:8.2f} {1.0:7.2f}")
    print(f"{'env.step, gt perception':38s} {step * 1e3:8.2f} {step / raw:7.2f}")
    print(f"env steps per second (1 env, 1 core): {1.0 / step:.1f}")
    env.close()


if __name__ == "__main__":
    main()
