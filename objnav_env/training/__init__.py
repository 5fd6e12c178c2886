"""Training engines that the offline commands drive.

- :mod:`objnav_env.training.ppo`: SB3 PPO on the env (vector envs, the direction head's
  feedback, atomic checkpoints, resumable runs, periodic val evaluation);
  ``python train.py`` is its command line.
- :mod:`objnav_env.training.ray_vec_env`: an SB3 ``VecEnv`` whose envs are Ray actors
  (``train.py --vec-env ray``).

This layer sits above evaluation and the integrations (a run evaluates itself on val) and
below :mod:`objnav_env.pipelines`, which holds only command-line entry points.
"""
