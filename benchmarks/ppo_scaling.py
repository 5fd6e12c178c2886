"""How a PPO run scales with workers: measured per-worker and learner costs, and a plan.

``python benchmarks/ppo_scaling.py`` measures, in one run on this machine, for a training
recipe (default ``agents/ppo/scratch.json``, the paper's agent):

- **one worker's env rate**: env steps per second of one env stepping random actions (its
  resets included), which is what each ``SubprocVecEnv`` worker or RLlib env runner does;
- **the learner's cost**: seconds of policy forward passes per env step (one batched pass per
  step over ``n_envs`` observations) and seconds of PPO update per collected step (the
  recipe's epochs and minibatches), timed in this process.

From these it prints the steps per second and the hours a 20 M-step run takes with N workers
on one machine with N + 1 cores (workers step in parallel; the learner's forward passes and
updates are serial): ``rate(N) = 1 / (1 / (N * worker_rate) + forward_s / N + update_s)``. This
is a model from measured parts, not a measurement of N workers: it ignores pipe latency and
shared memory bandwidth, so treat it as an upper bound and check it with
``benchmarks/ppo_throughput.py`` on the machine you plan to use.

``--quick`` times a few dozen steps (a smoke test).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym

from objnav_env.agents.ppo.settings import PPOSettings

ROOT = Path(__file__).resolve().parents[1]
#: Worker counts of the plan.
WORKERS = (1, 2, 8, 16, 32, 64)
#: Steps of the planned run (the paper's).
PLANNED_STEPS = 20_000_000


def worker_rate(settings: PPOSettings, steps: int) -> float:
    """Env steps per second of one env taking random actions, resets included."""
    env = gym.make(f"objnav_env:{settings.env_id}", split="train", **settings.env_kwargs())
    env.reset(seed=settings.seed)
    env.action_space.seed(settings.seed)
    for _ in range(10):  # warm-up: the first scene load, caches
        env.step(env.action_space.sample())
    started = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - started)
    env.close()
    return rate


def learner_costs(settings: PPOSettings, rollouts: int) -> tuple[float, float]:
    """(forward seconds per env step, update seconds per collected step) of the recipe's model,
    with ``settings.n_envs`` envs in this process (their stepping is not timed)."""
    import torch

    from objnav_env.training.ppo import (
        UpdateThreads,
        make_model,
        make_vec_env,
        with_direction_feedback,
    )

    torch.set_num_threads(settings.threads)
    env = with_direction_feedback(settings, make_vec_env(replace(settings, vec_env="inline")))
    model = make_model(settings, env)
    threads = UpdateThreads(settings)
    model.learn(settings.n_steps * settings.n_envs, callback=threads)  # fills the buffer, warms up
    observation = model._last_obs  # noqa: SLF001 - the learner's own batch of observations
    torch.set_num_threads(settings.threads)
    torch.backends.mkldnn.enabled = False
    tensor, _ = model.policy.obs_to_tensor(observation)
    passes = settings.n_steps * rollouts
    started = time.perf_counter()
    with torch.no_grad():
        for _ in range(passes):
            model.policy(tensor)
    forward = (time.perf_counter() - started) / passes
    torch.set_num_threads(settings.update_threads)
    torch.backends.mkldnn.enabled = True
    started = time.perf_counter()
    for _ in range(rollouts):
        model.train()
    update = (time.perf_counter() - started) / (rollouts * settings.n_steps * settings.n_envs)
    env.close()
    return forward, update


def planned_rate(
    workers: int, worker_steps_per_s: float, forward_s: float, update_s: float
) -> float:
    """Modelled steps/s of ``workers`` parallel workers and one serial learner."""
    return 1.0 / (1.0 / (workers * worker_steps_per_s) + forward_s / workers + update_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--config",
        type=Path,
        default=ROOT / "agents" / "ppo" / "scratch.json",
        help="PPO settings JSON",
    )
    parser.add_argument(
        "--steps", type=int, default=2000, help="timed env steps of the worker (default 2000)"
    )
    parser.add_argument("--rollouts", type=int, default=3, help="timed PPO updates (default 3)")
    parser.add_argument(
        "--quick", action="store_true", help="a few dozen steps and one small update (a smoke test)"
    )
    args = parser.parse_args()
    settings = PPOSettings.load(args.config)
    steps, rollouts = args.steps, args.rollouts
    if args.quick:
        settings = replace(settings, n_steps=16, batch_size=16, n_epochs=1)
        steps, rollouts = 32, 1
    per_worker = worker_rate(settings, steps)
    forward, update = learner_costs(settings, rollouts)
    print(
        f"recipe: {args.config.name} ({settings.n_envs} envs, n_steps {settings.n_steps}, batch {settings.batch_size}, "
        f"{settings.n_epochs} epochs)"
    )
    print(f"one worker: {per_worker:.1f} env steps/s (random actions, resets included)")
    print(
        f"learner: forward {1e3 * forward:.2f} ms per env step ({settings.n_envs} observations), "
        f"update {1e3 * update:.3f} ms per collected step"
    )
    print(
        f"\n| workers | modelled steps/s | ratio to 1 worker | hours for {PLANNED_STEPS / 1e6:.0f} M steps |"
    )
    print("|---:|---:|---:|---:|")
    single = planned_rate(1, per_worker, forward, update)
    for workers in WORKERS:
        rate = planned_rate(workers, per_worker, forward, update)
        print(
            f"| {workers} | {rate:.0f} | {rate / single:.2f} | {PLANNED_STEPS / rate / 3600:.1f} |"
        )
    print(f"\nthe learner alone caps the rate at {1 / update:.0f} steps/s (update) on this machine")


if __name__ == "__main__":
    main()
