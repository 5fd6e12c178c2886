"""Adapters for other RL libraries: what they need that Gymnasium's API does not say.

- :mod:`objnav_env.integrations.torchrl`: a ``GymEnv`` with a typed info reader;
- :mod:`objnav_env.integrations.rllib`: ``register_env`` and an RLlib PPO config;
- :mod:`objnav_env.integrations.rl_zoo3`: rl_zoo3 hyperparameters
  (``--conf-file objnav_env.integrations.rl_zoo3``).

Each imports its library only when used; none is needed by the env itself. Recipes:
``docs/integrations.md`` and ``examples/``.
"""

from __future__ import annotations


def registered_name(env_id: str) -> str:
    """``gymnasium.make``'s name for a registered ID given with or without the
    ``objnav_env:`` prefix (the prefix imports the package, which registers the IDs)."""
    return env_id if ":" in env_id else f"objnav_env:{env_id}"
