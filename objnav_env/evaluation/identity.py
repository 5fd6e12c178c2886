"""What makes two evaluations the same one: the fingerprint a resume must match.

An evaluation's records depend on more than its flags: the bytes of the policy's checkpoint,
the perception model's weights and fitted temperature, the methods' tuned parameters and the
episode file. :func:`fingerprint` hashes and lists them; ``evaluate.py`` records it in the
results' ``settings`` and the episode log's header, and :func:`differences` names every field
in which an earlier run differs, with both values.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from objnav_env.agents import POLICIES
from objnav_env.evaluation.jobs import EvaluationRequest, checkpoint_label
from objnav_env.mapping.methods.configs import tuned_params
from objnav_env.perception import Perception
from objnav_env.scene.dataset.library import split_dir

#: Hex digits kept of each SHA-256 (64 bits: ample to tell files apart).
DIGEST_DIGITS = 16


def file_digest(path: Path) -> str:
    """The first :data:`DIGEST_DIGITS` hex digits of ``path``'s SHA-256."""
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:DIGEST_DIGITS]


def row_checkpoints(request: EvaluationRequest) -> dict[str, Path]:
    """Method key -> the checkpoint file that row's policy loads (rows whose policy takes no
    checkpoint, or whose name names no file, are left out)."""
    policy = POLICIES.get(request.policy)
    files: dict[str, Path] = {}
    for spec in request.specs:
        perception_name = spec.perception_of(request.perception)
        name = checkpoint_label(
            request.policy, request.policy_kwargs, perception_name, spec.key, _tuning(request)
        )
        path = policy.checkpoint_file(name) if name else None
        if path is not None:
            files[spec.key] = path
    return files


def fingerprint(request: EvaluationRequest, perception: Perception) -> dict[str, Any]:
    """What changes ``request``'s episodes beyond its flags, as JSON-ready values.

    Args:
        request: the evaluation.
        perception: its perception model, built (its data files and temperature are read).

    Returns:
        ``protocol`` (the scoring protocol asked for, "" for the policy's default), ``episodes_file``
        (digest of the split's episode file), ``perception_files`` (file name → digest of the
        model's weights and calibration), ``temperature`` (the fitted one; None for models without
        probabilities), ``checkpoints`` (method key → digest of the checkpoint that row's policy
        loads; only for policies with checkpoints) and ``method_params`` (method key → the tuned
        parameters it runs with).
    """
    checkpoints = {key: file_digest(path) for key, path in row_checkpoints(request).items()}
    temperature = None
    if perception.provides_probabilities:
        try:
            temperature = round(float(perception.fitted_temperature()), 6)
        except (FileNotFoundError, ValueError):
            temperature = None  # an uncalibrated model: only uncalibrated rows can run
    episodes = split_dir(request.split, _dataset_dir(request)) / "episodes.json"
    return {
        "protocol": request.protocol or "",
        "episodes_file": file_digest(episodes) if episodes.is_file() else "",
        "perception_files": {
            path.name: file_digest(path)
            for path in getattr(perception, "data_files", ())
            if path.is_file()
        },
        "temperature": temperature,
        "checkpoints": checkpoints,
        "method_params": {
            spec.key: tuned_params(
                spec.perception_of(request.perception), spec, tuning=_tuning(request)
            )
            for spec in request.specs
        },
    }


#: Fingerprint fields keyed by method: compared only for methods both runs have (a method set
#: that differs is refused on its own, by name).
PER_METHOD_FIELDS = ("checkpoints", "method_params")


def settings_differences(theirs: Mapping[str, Any], mine: Mapping[str, Any]) -> list[str]:
    """:func:`differences` of two runs' ``settings``, their fingerprints' per-method fields
    restricted to the methods both have; a fingerprint only one side records is not compared
    (files written before fingerprints were)."""
    theirs, mine = dict(theirs), dict(mine)
    if "fingerprint" not in theirs or "fingerprint" not in mine:
        theirs.pop("fingerprint", None)
        mine.pop("fingerprint", None)
    else:
        theirs["fingerprint"], mine["fingerprint"] = (
            dict(theirs["fingerprint"]),
            dict(mine["fingerprint"]),
        )
        for name in PER_METHOD_FIELDS:
            old, new = theirs["fingerprint"].get(name, {}), mine["fingerprint"].get(name, {})
            both = set(old) & set(new)
            theirs["fingerprint"][name] = {k: v for k, v in old.items() if k in both}
            mine["fingerprint"][name] = {k: v for k, v in new.items() if k in both}
    return differences(theirs, mine)


def differences(theirs: Any, mine: Any, prefix: str = "") -> list[str]:
    """Every field in which ``theirs`` (an earlier run's) differs from ``mine``, as
    ``"field: theirs (this run: mine)"``; nested mappings are compared field by field and
    named with dots (``env_options.task.max_steps``)."""
    if isinstance(theirs, Mapping) and isinstance(mine, Mapping):
        found: list[str] = []
        for key in sorted(set(theirs) | set(mine), key=str):
            name = f"{prefix}.{key}" if prefix else str(key)
            if key not in theirs:
                found.append(f"{name}: not recorded (this run: {mine[key]!r})")
            elif key not in mine:
                found.append(f"{name}: {theirs[key]!r} (this run: not set)")
            else:
                found.extend(differences(theirs[key], mine[key], name))
        return found
    if theirs != mine:
        return [f"{prefix or 'value'}: {theirs!r} (this run: {mine!r})"]
    return []


def _tuning(request: EvaluationRequest) -> str:
    return str(request.env_options.get("tuning", "shortest_path"))


def _dataset_dir(request: EvaluationRequest) -> Path | None:
    folder = request.env_options.get("dataset_dir")
    return Path(folder) if folder else None
