"""The ``info`` dict of :class:`~objnav_env.envs.objnav_env.ObjNavEnv` and its types.

Every ``info`` (reset and step alike) holds the same keys, so vector envs and other
libraries' info readers (torchrl's ``auto_register_info_dict``, SB3's ``EvalCallback``) can
type it once:

- strings: ``episode_id``, ``scene``, ``target``, ``renderer`` (the renderer drawing the
  frames, ``"gl"`` or ``"tiny"`` once ``"auto"`` is resolved) (:data:`STRING_KEYS`);
- ``pose``: ``float32`` array ``(x, y, yaw)``, metres and radians in the world frame;
- ``steps``: ``int64``; ``collided``, ``found``, ``found_rule``, ``is_success``: ``bool_``
  (``found``: a found decision was raised this step; ``found_rule``: the method's found
  rule fires at the pose, which is the same as ``found`` unless the policy raises the
  decisions, ``found_decision="policy"``);
- every other number: ``float64`` scalars, in ``reward_terms`` (name → reward) and
  ``metrics`` (name → value) as well.

The metrics (:data:`METRIC_KEYS`, the numeric keys of :data:`objnav_env.core.metrics.METRICS`,
telemetry included; the text ones, such as ``accepted_category``, are strings at the top
level only) are
the episode's *so far* (frozen at the first found decision) on
every step, so the step that ends an episode carries them whoever ends it: the env itself
or a ``TimeLimit`` wrapper. They are also at the top level of ``info``, with
``is_success`` (SB3's and rl_zoo3's success key) next to ``success``.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Integral, Real
from typing import Any

import numpy as np

from objnav_env.core.metrics import NUMERIC_METRIC_KEYS, TEXT_KEYS

#: The keys whose values are strings (with the text metrics, e.g. ``accepted_category``).
STRING_KEYS: tuple[str, ...] = ("episode_id", "scene", "target", "renderer", *TEXT_KEYS)

#: The numeric episode metrics and telemetry (``float64``; rates are 0/1 per episode,
#: distances in metres, steps -1 where an event never happened): the numeric keys of
#: :data:`objnav_env.core.metrics.METRICS`.
METRIC_KEYS: tuple[str, ...] = NUMERIC_METRIC_KEYS

#: Every numeric key → (shape, numpy dtype): what a spec for another library's info reader needs.
NUMERIC_KEYS: dict[str, tuple[tuple[int, ...], type]] = {
    "pose": ((3,), np.float32),
    "steps": ((), np.int64),
    "collided": ((), np.bool_),
    "found": ((), np.bool_),
    "found_rule": ((), np.bool_),
    "is_success": ((), np.bool_),
    **{key: ((), np.float64) for key in METRIC_KEYS},
}

#: The keys whose values are dicts of ``float64``: ``reward_terms`` (term → reward) and
#: ``metrics`` (:data:`METRIC_KEYS` again, for code that wants them in one place).
DICT_KEYS: tuple[str, ...] = ("reward_terms", "metrics")


def numpy_typed(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with Python numbers as numpy scalars (bool → ``bool_``, int → ``int64``,
    float → ``float64``); strings, arrays and nested dicts (converted alike) pass."""
    typed: dict[str, Any] = {}
    for key, value in values.items():
        if isinstance(value, Mapping):
            typed[key] = numpy_typed(value)
        elif isinstance(value, (bool, np.bool_)):
            typed[key] = np.bool_(value)
        elif isinstance(value, Integral):
            typed[key] = np.int64(value)
        elif isinstance(value, Real):
            typed[key] = np.float64(value)
        else:
            typed[key] = value
    return typed


def plain(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with numpy scalars back as Python numbers (for JSON)."""
    return {
        key: value.item() if isinstance(value, np.generic) else value
        for key, value in values.items()
    }


def episode_record(info: dict[str, Any]) -> dict[str, Any]:
    """An episode's result as evaluation stores it: its metrics, ids and step count
    (from the info of the step that ended it)."""
    record = plain(info["metrics"])
    record.update({key: str(info[key]) for key in TEXT_KEYS if key in info})
    record.update(
        episode_id=info["episode_id"],
        scene=info["scene"],
        target=info["target"],
        steps=int(info["steps"]),
    )
    return record
