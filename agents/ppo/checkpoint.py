"""Reading an SB3 PPO checkpoint without running code from it.

An SB3 ``.zip`` holds ``data`` (JSON, in which the spaces, the schedules and the policy class
are base64 cloudpickles), ``policy.pth`` / ``policy.optimizer.pth`` / ``pytorch_variables.pth``
(torch, which SB3 loads with ``weights_only=True``) and two text members. ``PPO.load``
unpickles the cloudpickles with ``cloudpickle.loads``: whoever made the file runs code on the
machine that loads it. :func:`safe_objects` decodes each of them here instead, with
:func:`~objnav_env.core.safe_pickle.restricted_loads` and :data:`allowed_globals` (gymnasium
spaces, numpy arrays and generators, SB3's schedules, policies and buffers, our policy),
and hands the results to ``PPO.load`` as ``custom_objects``, so that SB3 never unpickles
anything itself. The archive is read once, into memory, within
:data:`~objnav_env.core.limits.CHECKPOINT_MB`, and SB3 loads that copy: the file cannot change
between the check and the load.
"""

from __future__ import annotations

import base64
import binascii
import codecs
import collections
import io
import json
import pickle
import zipfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from objnav_env.core.limits import (
    CHECKPOINT_MB,
    TRUST_HINT,
    UnsafeInputError,
    checkpoints_trusted,
)
from objnav_env.core.safe_pickle import restricted_loads

#: The key SB3 marks a cloudpickled entry of ``data`` with.
SERIALIZED = ":serialized:"


@dataclass(frozen=True)
class CheckpointFile:
    """A checkpoint read into memory within the size cap.

    Attributes:
        path: the file.
        raw: its bytes (what ``PPO.load`` reads, as a ``BytesIO``).
        data: its ``data`` member decoded as JSON (the cloudpickles still base64 strings).
    """

    path: Path
    raw: bytes
    data: dict[str, Any]

    def stream(self) -> io.BytesIO:
        """A fresh stream over :attr:`raw`."""
        return io.BytesIO(self.raw)


def read_checkpoint(path: str | Path) -> CheckpointFile:
    """The checkpoint's bytes and its ``data`` JSON, with the file and its members' total
    uncompressed size within :data:`~objnav_env.core.limits.CHECKPOINT_MB`.

    Raises:
        UnsafeInputError: the file or its decompressed members are over the cap.
        zipfile.BadZipFile, KeyError, ValueError: not a readable SB3 checkpoint.
        OSError: the file cannot be read.
    """
    path = Path(path)
    CHECKPOINT_MB.check(path, path.stat().st_size, "the file")
    raw = path.read_bytes()
    CHECKPOINT_MB.check(path, len(raw), "the file")
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        # zipfile stops each member at its declared size, so the declared sizes bound the work
        members = archive.infolist()
        CHECKPOINT_MB.check(
            path, sum(member.file_size for member in members), "its members' decompressed size"
        )
        data = json.loads(archive.read("data"))
    if not isinstance(data, dict):
        raise ValueError(f"{path}: its data member is not a JSON object")
    return CheckpointFile(path, raw, data)


@lru_cache(maxsize=1)
def allowed_globals() -> dict[tuple[str, str], Any]:
    """``(module, name)`` -> object: the globals a checkpoint's pickles may name.

    Data types only: gymnasium spaces, numpy dtypes, arrays, scalars and random generators,
    ``collections`` containers, SB3's schedules, policy and rollout-buffer classes, and this
    package's policy and extractor (also under the module names of checkpoints saved before
    the policies moved into ``objnav_env.agents``). Numpy's objects are listed under both
    ``numpy.core`` (numpy 1) and ``numpy._core`` (numpy 2).
    """
    import gymnasium.spaces as spaces
    import numpy as np
    import numpy.random._pickle as random_pickle
    import numpy.random.bit_generator as bit_generator
    from stable_baselines3.common import buffers, policies, utils

    from objnav_env.agents.ppo.direction import DirectionPolicy
    from objnav_env.agents.ppo.extractor import EgoMapExtractor

    multiarray = np._core.multiarray if hasattr(np, "_core") else np.core.multiarray
    numeric = np._core.numeric if hasattr(np, "_core") else np.core.numeric
    allowed: dict[tuple[str, str], Any] = {
        ("numpy", "dtype"): np.dtype,
        ("numpy", "ndarray"): np.ndarray,
    }
    for core in ("numpy.core", "numpy._core"):
        allowed[(f"{core}.multiarray", "_reconstruct")] = _empty_array
        allowed[(f"{core}.multiarray", "scalar")] = multiarray.scalar
        allowed[(f"{core}.numeric", "_frombuffer")] = numeric._frombuffer
    for name in ("__generator_ctor", "__bit_generator_ctor", "__randomstate_ctor"):
        allowed[("numpy.random._pickle", name)] = getattr(random_pickle, name)
    for name in ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64"):
        generator = getattr(np.random, name)
        allowed[(generator.__module__, name)] = generator
    allowed[("numpy.random.bit_generator", "SeedSequence")] = bit_generator.SeedSequence
    allowed[("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence")] = vars(bit_generator)[
        "__pyx_unpickle_SeedSequence"
    ]
    for space in ("Box", "Dict", "Discrete", "MultiBinary", "MultiDiscrete", "Tuple"):
        kind = getattr(spaces, space)
        allowed[(kind.__module__, space)] = kind
    allowed[("collections", "deque")] = collections.deque
    allowed[("_codecs", "encode")] = codecs.encode  # protocol-2 pickles' bytes
    allowed[("collections", "OrderedDict")] = collections.OrderedDict
    for name in ("FloatSchedule", "ConstantSchedule", "LinearSchedule"):
        if hasattr(utils, name):
            allowed[("stable_baselines3.common.utils", name)] = getattr(utils, name)
    for name in ("ActorCriticPolicy", "ActorCriticCnnPolicy", "MultiInputActorCriticPolicy"):
        allowed[("stable_baselines3.common.policies", name)] = getattr(policies, name)
    for name in ("RolloutBuffer", "DictRolloutBuffer"):
        allowed[("stable_baselines3.common.buffers", name)] = getattr(buffers, name)
    for module in ("objnav_env.agents.ppo", "agents.ppo"):
        allowed[(f"{module}.direction", "DirectionPolicy")] = DirectionPolicy
        allowed[(f"{module}.extractor", "EgoMapExtractor")] = EgoMapExtractor
    return allowed


def _empty_array(subtype: type, shape: Any, dtype: Any) -> Any:
    """numpy's ``_reconstruct`` as numpy's own pickles call it: an empty ``ndarray`` that
    ``BUILD`` then fills from the pickle's bytes. Any other shape would allocate what the file
    asks before any byte of it is read, so it is refused.

    Raises:
        ValueError: another type or a non-empty shape.
    """
    import numpy as np

    if subtype is not np.ndarray or tuple(shape) != (0,):
        raise ValueError(f"an array is rebuilt as {getattr(subtype, '__name__', subtype)}{shape!r}")
    return np.ndarray.__new__(np.ndarray, (0,), dtype)


@lru_cache(maxsize=1)
def _callables() -> tuple[Any, ...]:
    """The allowed globals a pickle may call (``REDUCE``): data reconstructors only."""
    allowed = allowed_globals()
    names = {
        "dtype",
        "_reconstruct",
        "scalar",
        "_frombuffer",
        "__generator_ctor",
        "__bit_generator_ctor",
        "__randomstate_ctor",
        "__pyx_unpickle_SeedSequence",
        "deque",
        "OrderedDict",
        "encode",
    }
    return tuple(value for (_, name), value in allowed.items() if name in names)


def safe_objects(checkpoint: CheckpointFile, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """Every cloudpickled entry of the checkpoint's ``data``, decoded without running code.

    Args:
        checkpoint: the read checkpoint.
        skip: entries the caller replaces (``custom_objects``), left undecoded.

    Returns:
        entry name -> object, for ``PPO.load(custom_objects=...)``.

    Raises:
        UnsafeInputError: an entry names a global outside :func:`allowed_globals` or calls
            one that is not a data reconstructor; or ``policy_class`` is not a policy class.
        ValueError: an entry is not a readable pickle.
    """
    decoded: dict[str, Any] = {}
    for key, item in checkpoint.data.items():
        if key in skip or not (isinstance(item, dict) and SERIALIZED in item):
            continue
        source = f"{checkpoint.path} (data.{key})"
        try:
            payload = base64.b64decode(str(item[SERIALIZED]).encode(), validate=True)
            decoded[key] = restricted_loads(payload, allowed_globals(), _callables(), source=source)
        except UnsafeInputError as error:
            raise _with_trust_hint(error) from None
        except (binascii.Error, pickle.UnpicklingError, EOFError, ValueError, TypeError) + (
            AttributeError,
            IndexError,
            KeyError,
        ) as error:  # what a corrupt pickle raises; binascii.Error is a ValueError
            raise ValueError(
                f"{source}: not a readable pickle ({type(error).__name__}: {error})"
            ) from None
    policy = decoded.get("policy_class")
    policies = {value for value in allowed_globals().values() if isinstance(value, type)}
    if "policy_class" in decoded and not (
        isinstance(policy, type) and policy in policies and hasattr(policy, "predict")
    ):
        raise UnsafeInputError(
            checkpoint.path,
            f"its policy_class is {policy!r}, not an SB3 policy class; {TRUST_HINT}",
        )
    return decoded


def _with_trust_hint(error: UnsafeInputError) -> UnsafeInputError:
    """The refusal of a pickle, with how to load it anyway when its author is trusted."""
    reason = str(error)[len(error.path) + 2 :]
    return UnsafeInputError(error.path, f"{reason}; {TRUST_HINT}", error.limit)


def verify_checkpoint(path: str | Path) -> CheckpointFile:
    """Read a checkpoint and decode all its pickles, loading nothing: what a command checks
    before it starts anything that writes (``train.py --init/--resume``, ``evaluate.py``).

    With ``--trust-checkpoint`` (:func:`~objnav_env.core.limits.checkpoints_trusted`) only the
    size cap is checked: SB3's unpickler will run the pickles.

    Raises:
        UnsafeInputError: over the size cap, or a pickle holds more than data (naming
            ``--trust-checkpoint``).
        zipfile.BadZipFile, KeyError, ValueError, OSError: not a readable SB3 checkpoint.
    """
    checkpoint = read_checkpoint(path)
    if not checkpoints_trusted():
        safe_objects(checkpoint)
    return checkpoint
