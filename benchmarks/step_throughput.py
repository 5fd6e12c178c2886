"""Env step cost against the raw render: ``python benchmarks/step_throughput.py``.

Prints, measured in one run on one shipped val scene at the env's default settings (and
``--renderer``): the raw render of the whole scene for the env's camera (the reference:
pybullet's ``getCameraImage``, or the one GL draw for ``renderer="gl"``), the ``env.step``
time with ground-truth perception, their ratio, and env steps per second. The timing is
:func:`performance.interleaved_steps`, the one the full table (``benchmarks/performance.py``)
uses. ``--recipe agents/ppo/scratch.json`` steps the env a PPO recipe trains with instead (its
env options: ego-map crops, perception, method) on the same scene. ``--quick`` times a few
steps (a smoke test; the same code paths).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from performance import interleaved_steps, make_env  # noqa: E402

#: Timed steps of ``--quick``.
QUICK_STEPS = 5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="ObjNav-v0")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument(
        "--renderer", default="auto", help="the env's renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--recipe", type=Path, help="a PPO settings file whose env options to step with"
    )
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_STEPS} steps (a smoke test)")
    args = parser.parse_args()
    options: dict = {}
    if args.recipe is not None:
        from objnav_env.agents.ppo.settings import PPOSettings

        recipe = PPOSettings.load(args.recipe)
        # the recipe's episode limit left out: the timed steps run past found decisions
        options = {k: v for k, v in recipe.env_kwargs().items() if k != "task"}
        args.env_id = recipe.env_id
    env = make_env(env_id=args.env_id, renderer=args.renderer, **options)
    step, raw = interleaved_steps({"env": env}, QUICK_STEPS if args.quick else args.steps)["env"]
    base = env.unwrapped
    camera = base.config.camera
    print(
        f"env {args.env_id}, camera {camera.width}x{camera.height}, renderer {base.renderer}, "
        f"scene {base.assets.scene.name}"
    )
    print(f"{'measure':38s} {'ms':>8s} {'ratio':>7s}")
    print(f"{'raw render (reference)':38s} {raw * 1e3:8.2f} {1.0:7.2f}")
    label = f"env.step, {base.config.perception} perception"
    print(f"{label:38s} {step * 1e3:8.2f} {step / raw:7.2f}")
    print(f"env steps per second (1 env, 1 core): {1.0 / step:.1f}")
    env.close()


if __name__ == "__main__":
    main()
