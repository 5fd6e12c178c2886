"""PPO training throughput with the real env: steps per second with 1 and 2 envs.

``python benchmarks/ppo_throughput.py`` trains the shipped settings (ground truth, ego maps)
for a fixed number of steps with ``n_envs`` = 1 and 2 and prints env steps per second of
the whole loop (rollouts and updates), and the 2-env / 1-env ratio. ``--ray`` also trains
with 2 envs as Ray actors (``vec_env="ray"``, a local Ray) and prints its ratio to the
2-process ``SubprocVecEnv``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from objnav_env.agents.ppo.settings import PPOSettings

from objnav_env.pipelines.train_ppo import make_model, make_vec_env


def steps_per_second(settings: PPOSettings, steps: int) -> float:
    """Env steps per second of ``model.learn`` (rollouts and updates) after a warm-up."""
    import torch

    torch.set_num_threads(settings.threads)
    env = make_vec_env(settings)
    model = make_model(settings, env)
    model.learn(settings.n_steps * settings.n_envs)  # warm-up: spawn, first rollout
    started = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - started)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2048)
    parser.add_argument("--ray", action="store_true", help="also measure 2 envs as Ray actors")
    args = parser.parse_args()
    base = PPOSettings()
    rates = {}
    for n in (1, 2):
        rates[n] = steps_per_second(replace(base, n_envs=n, n_steps=base.n_steps * 2 // n), args.steps)
        print(f"{n} env(s): {rates[n]:.1f} PPO steps/s")
    print(f"2 envs / 1 env: {rates[2] / rates[1]:.2f}")
    if args.ray:
        from objnav_env.evaluation.distributed import init_ray

        init_ray(num_cpus=2)
        ray_rate = steps_per_second(replace(base, n_envs=2, n_steps=base.n_steps, vec_env="ray"), args.steps)
        print(f"2 Ray env actors: {ray_rate:.1f} PPO steps/s ({ray_rate / rates[2]:.2f}x the 2-process SubprocVecEnv)")


if __name__ == "__main__":
    main()
