"""PPO training throughput with the real env: steps per second with 1 and 2 envs.

``python benchmarks/ppo_throughput.py`` trains the default ``PPOSettings`` (ground truth, ego
maps) for a fixed number of steps with ``n_envs`` = 1 and 2 and prints env steps per second of
the whole loop (rollouts and updates), and the 2-env / 1-env ratio. ``--ray`` also trains
with 2 envs as Ray actors (``vec_env="ray"``, a local Ray) and prints its ratio to the
2-process ``SubprocVecEnv``. ``--quick`` trains a few dozen steps per setting (a smoke test;
the same code paths, including the spawned workers).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.training.ppo import UpdateThreads, make_model, make_vec_env, with_direction_feedback

#: ``--quick``: timed steps, rollout steps per update over all envs, minibatch size.
QUICK_STEPS, QUICK_ROLLOUT, QUICK_BATCH = 32, 32, 16


def steps_per_second(settings: PPOSettings, steps: int) -> float:
    """Env steps per second of ``model.learn`` (rollouts and updates, wall clock) after a
    warm-up rollout (``settings.n_steps`` steps per env, untimed: worker spawn, first update).

    Args:
        settings: the training settings (envs, rollout length, network, env options).
        steps: env steps to time, summed over the envs (rounded up to whole rollouts).

    Returns:
        Env steps per second, summed over the envs.
    """
    import torch

    torch.set_num_threads(settings.threads)
    env = with_direction_feedback(
        settings, make_vec_env(settings)
    )  # the direction task's wrapper, if on
    model = make_model(settings, env)
    threads = UpdateThreads(
        settings
    )  # as train.py: settings.threads in rollouts, update_threads in updates
    model.learn(
        settings.n_steps * settings.n_envs, callback=threads
    )  # warm-up: spawn, first rollout
    before = model.num_timesteps
    started = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False, callback=threads)
    # learn() collects whole rollouts, so it may take a few more steps than asked for
    rate = (model.num_timesteps - before) / (time.perf_counter() - started)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2048)
    parser.add_argument("--ray", action="store_true", help="also measure 2 envs as Ray actors")
    parser.add_argument(
        "--renderer", default="auto", help="the envs' renderer option (auto, gl, tiny, egl)"
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_STEPS} timed steps per setting (a smoke test)"
    )
    args = parser.parse_args()
    base = PPOSettings()
    base = replace(base, env_options={**base.env_options, "renderer": args.renderer})
    rollout, steps = base.n_steps * 2, args.steps
    if args.quick:
        base = replace(base, batch_size=QUICK_BATCH)
        rollout, steps = QUICK_ROLLOUT, QUICK_STEPS
    rates = {}
    for n in (1, 2):
        rates[n] = steps_per_second(replace(base, n_envs=n, n_steps=rollout // n), steps)
        print(f"{n} env(s): {rates[n]:.1f} PPO steps/s")
    print(f"2 envs / 1 env: {rates[2] / rates[1]:.2f}")
    if args.ray:
        from objnav_env.evaluation.distributed import init_ray

        init_ray(num_cpus=2)
        ray_rate = steps_per_second(
            replace(base, n_envs=2, n_steps=rollout // 2, vec_env="ray"), steps
        )
        print(
            f"2 Ray env actors: {ray_rate:.1f} PPO steps/s ({ray_rate / rates[2]:.2f}x the 2-process SubprocVecEnv)"
        )


if __name__ == "__main__":
    main()
