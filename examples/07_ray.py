"""Scale out with Ray: PPO with env workers as Ray actors, and an evaluation split into Ray tasks.

Without ``--address`` a local Ray starts; with one (``auto``, ``ray://HEAD:10001``) the same
code runs on a cluster whose nodes have objnav_env installed. Needs ``pip install -e ".[ray]"``.

    python examples/07_ray.py --steps 256 --episodes 4
"""

from __future__ import annotations

import argparse
from pathlib import Path

from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.evaluation import PAPER_COLUMNS, EvaluationRequest, evaluate_methods, format_table
from objnav_env.evaluation.distributed import init_ray, ray_runner
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.training.ppo import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--address", default=None, help="Ray cluster address (default: a local Ray)"
    )
    parser.add_argument("--envs", type=int, default=2, help="env actors for PPO")
    parser.add_argument("--steps", type=int, default=256)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--out", type=Path, default=Path("runs/examples/ray_ppo"))
    args = parser.parse_args()
    init_ray(args.address)

    # 1. PPO: the learner here, the envs in Ray actors (what `train.py --vec-env ray` does).
    settings = PPOSettings(
        n_envs=args.envs,
        vec_env="ray",
        ray_address=args.address or "",
        total_steps=args.steps,
        n_steps=max(32, args.steps // args.envs),
        batch_size=64,
        checkpoint_every=args.steps,
        env_options={
            "perception": "gt",
            "method": "ground_truth",
            "ego_maps": {"pixels": 32},
            "task": {"max_steps": 200},
        },
    )
    model = train(settings, args.out, progress=False, evaluate=False)
    print(
        f"PPO: {model.num_timesteps} steps with {args.envs} Ray env actors -> {args.out / 'latest.zip'}"
    )

    # 2. Evaluation: episode batches as Ray tasks; the table equals a local run's.
    specs = [MethodConfig.parse("latest"), MethodConfig.parse("weighted_averaging")]
    request = EvaluationRequest(
        "ObjNav-v0",
        "frontier",
        "noisy",
        specs,
        "val",
        args.episodes,
        {"task": {"max_steps": 200}},
        batch_size=2,
    )
    rows, _ = evaluate_methods(request, progress=False, runner=ray_runner(args.address, False))
    print(format_table(rows, PAPER_COLUMNS))


if __name__ == "__main__":
    main()
