"""rl_zoo3 hyperparameters for PPO on the registered IDs (``--conf-file`` this module).

::

    python -m rl_zoo3.train --algo ppo --env ObjNav-v0 --gym-packages objnav_env \\
        --conf-file objnav_env.integrations.rl_zoo3 --vec-env subproc -n 100000

``--gym-packages objnav_env`` imports the package, which registers the IDs. Both IDs use
the camera observation (``rgb``, ``depth``, ``gps``, ``compass``, ``objectgoal``) with
SB3's ``MultiInputPolicy`` (a NatureCNN on ``rgb``, the rest flattened). Env options go in
rl_zoo3's ``--env-kwargs`` (values are Python expressions), e.g. ``--env-kwargs
split:'"train"' task:'dict(max_steps=500)'``; every step's ``info`` has ``is_success``, so
rl_zoo3's evaluations report a success rate. The numbers are SB3's Atari-like PPO defaults
scaled to this 2-core CPU (4 envs, 128-step rollouts), not tuned here; see
``docs/training.md`` for the recipe that trained the shipped agent.
"""

from __future__ import annotations

from typing import Any

_PPO: dict[str, Any] = {
    "policy": "MultiInputPolicy",
    "n_timesteps": 1_000_000,
    "n_envs": 4,
    "n_steps": 128,
    "batch_size": 256,
    "n_epochs": 4,
    "learning_rate": 2.5e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.1,
    "ent_coef": 0.01,
    "vf_coef": 0.5,
}

#: rl_zoo3 reads ``hyperparams[env_id]`` for the algorithm given with ``--algo ppo``.
hyperparams: dict[str, dict[str, Any]] = {
    "ObjNav-v0": dict(_PPO),
    "ObjNavDiscrete-v0": dict(_PPO),
    "ObjNavHD-v0": dict(_PPO, n_envs=2),  # 640x480 frames: fewer envs per core
}
