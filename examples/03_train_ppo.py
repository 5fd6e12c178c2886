"""Train a small PPO agent on ground truth, then evaluate it on a few val episodes.

The settings are a ``PPOSettings`` (every field is also a ``train.py`` flag); the shipped
agent's recipe is in ``agents/ppo/checkpoints/ppo_gt.md``. A few thousand steps take a few
minutes here and learn little: this shows the loop, not a result.

    python examples/03_train_ppo.py --steps 2048 --out runs/examples/ppo
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym

from objnav_env.agents import POLICIES
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.evaluation import evaluate
from objnav_env.training.ppo import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=2048)
    parser.add_argument("--envs", type=int, default=2, help="SubprocVecEnv workers")
    parser.add_argument("--episodes", type=int, default=3, help="val episodes to evaluate on")
    parser.add_argument("--out", type=Path, default=Path("runs/examples/ppo"))
    args = parser.parse_args()

    settings = PPOSettings(
        n_envs=args.envs,
        total_steps=args.steps,
        n_steps=max(32, min(256, args.steps // args.envs)),
        batch_size=64,
        checkpoint_every=args.steps,
        env_options={
            "perception": "gt",
            "method": "ground_truth",
            "ego_maps": {"pixels": 32},
            "task": {"max_steps": 200},
        },
    )
    train(
        settings, args.out, progress=False, evaluate=False
    )  # writes latest.zip, settings.json, TensorBoard

    checkpoint = args.out / "latest.zip"
    options = POLICIES.get("ppo").env_options(
        checkpoint
    )  # the observation the checkpoint was trained on
    env = gym.make("objnav_env:ObjNav-v0", split="val", task={"max_steps": 200}, **options)
    row, _ = evaluate(
        env,
        POLICIES.build("ppo", env=env, checkpoint=checkpoint),
        args.episodes,
        {"policy": "ppo"},
        progress=False,
    )
    env.close()
    print(
        f"trained {args.steps} steps into {checkpoint}; val SR {row['SR']:.1f} %, SPL {row['SPL']:.1f} % "
        f"on {args.episodes} episodes"
    )


if __name__ == "__main__":
    main()
