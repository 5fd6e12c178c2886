"""torchrl: ``GymEnv("objnav_env:ObjNav-v0")`` works as it is; this adds the info.

torchrl's default info reader needs a numpy value for every key and cannot type strings or
nested dicts, both of which the env's ``info`` has (:mod:`objnav_env.envs.info`).
:func:`info_dict_reader` reads the numeric keys with specs known in advance (no dummy
rollout), so ``pose``, ``is_success``, ``spl``, ... land in the tensordict of every step.

Example:
    >>> from objnav_env.integrations.torchrl import make_env
    >>> env = make_env("ObjNav-v0", width=32, height=24)
    >>> env.rollout(3)["next", "spl"].shape
    torch.Size([3])
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from objnav_env.envs.info import NUMERIC_KEYS
from objnav_env.integrations import registered_name

if TYPE_CHECKING:
    from torchrl.envs import GymEnv, default_info_dict_reader


def info_dict_reader() -> default_info_dict_reader:
    """A torchrl info reader for every numeric ``info`` key, with its shape and dtype."""
    import torch
    from torchrl.data import Unbounded
    from torchrl.envs import default_info_dict_reader

    specs = {
        key: Unbounded(shape, dtype=torch.from_numpy(np.zeros(0, dtype)).dtype)
        for key, (shape, dtype) in NUMERIC_KEYS.items()
    }
    return default_info_dict_reader(list(specs), spec=specs)


def make_env(env_id: str = "ObjNav-v0", **options: Any) -> GymEnv:
    """``torchrl.envs.GymEnv`` of a registered ID (``ObjNav-v0``, ...) with :func:`info_dict_reader`.

    Args:
        env_id: a registered env ID, with or without the ``objnav_env:`` prefix.
        **options: env options (``gymnasium.make`` keywords) and ``GymEnv``'s own (``device``, ...).
    """
    from torchrl.envs import GymEnv

    return GymEnv(registered_name(env_id), **options).set_info_dict_reader(info_dict_reader())
