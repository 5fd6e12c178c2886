"""Val/train SR of a PPO checkpoint with the mean action, sampled actions and (for a model with
the direction head) the true direction shown: where does a gap between training and evaluation
come from?

usage: python studies/ppo_action_modes.py agents/ppo/checkpoints/ppo_scratch.zip --episodes 20
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

MODES = ("val_mean", "val_sampled", "val_mean_true_direction", "train_mean")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "checkpoint", type=Path, help="a train.py checkpoint (.zip in a run folder)"
    )
    parser.add_argument("--episodes", type=int, default=20, help="episodes per mode (default 20)")
    parser.add_argument(
        "--max-steps", type=int, default=500, help="step limit (default 500, the run's)"
    )
    parser.add_argument(
        "--modes", default=",".join(MODES), help=f"comma-separated, of {', '.join(MODES)}"
    )
    args = parser.parse_args()
    modes = [m for m in args.modes.split(",") if m]
    unknown = sorted(set(modes) - set(MODES))
    if unknown or not args.checkpoint.is_file():
        parser.error(f"unknown modes {unknown}" if unknown else f"no checkpoint {args.checkpoint}")

    import gymnasium as gym
    import numpy as np

    from objnav_env.agents.ppo.direction import TARGET_KEY
    from objnav_env.agents.ppo.policy import PPOPolicy, load_ppo, required_env_options
    from objnav_env.core.metrics import summarize
    from objnav_env.evaluation.rollout import run_episodes

    class TrueDirection(PPOPolicy):
        """Shows the env's ground-truth direction instead of the model's own prediction."""

        def act(self, observation):
            self._direction = np.asarray(observation["direction"], np.float32)
            return super().act({**observation, TARGET_KEY: self._direction})

    model = load_ppo(args.checkpoint, device="cpu")
    options = required_env_options(args.checkpoint)
    print("| mode | SR | SPL | seconds |\n|---|---:|---:|---:|")
    for mode in modes:
        split = mode.split("_")[0]
        env = gym.make(
            "objnav_env:ObjNav-v0", split=split, task={"max_steps": args.max_steps}, **options
        )
        kind = TrueDirection if mode.endswith("true_direction") else PPOPolicy
        policy = kind.from_model(model, deterministic="sampled" not in mode)
        start = time.time()
        row = summarize(run_episodes(env, policy, range(args.episodes), split, progress=False))
        print(
            f"| {mode} | {row['SR']:.1f} | {row['SPL']:.1f} | {time.time() - start:.0f} |",
            flush=True,
        )
        env.close()


if __name__ == "__main__":
    main()
