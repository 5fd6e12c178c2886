"""Fuzzing every reader of files others share: each input either loads or is refused with the
reader's own error, within a time bound, writing nothing.

:data:`FUZZ_TARGETS` is the table: a reader, the seed file it mutates, how it mutates it, and
the errors the reader documents. Per case hypothesis either flips, inserts and deletes bytes
of the seed (and may gzip or truncate it) or replaces one value of the decoded seed with random
JSON (or a path that leads out of the folder). A case fails on:

* a *foreign exception*: anything but the target's documented errors (a ``KeyError``, a
  ``RecursionError``, a ``MemoryError``...);
* a *hang*: a case running past :data:`HANG_S` (a ``SIGALRM`` stops it);
* an *outside write*: any file created, changed or removed in the case's folder, the
  template folder or the working directory.

The default run tries :data:`FAST_EXAMPLES` derandomized cases per target (seeded: the same
cases every run, ~15 s in all); ``pytest -m slow tests/test_fuzz_inputs.py`` tries
:data:`SLOW_EXAMPLES` random ones per target. ``--hypothesis-show-statistics`` prints the
count of cases each ran.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import gzip
import json
import os
import random
import shutil
import signal
import zipfile
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from objnav_env.agents.ppo.policy import CHECKPOINT_DIR, PPOPolicy
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.core.limits import UnsafeInputError
from objnav_env.envs.config import EnvConfig
from objnav_env.evaluation.episode_log import check_header, read_log
from objnav_env.scene.dataset.episodes import EpisodeSet, load_episodes, save_episodes
from objnav_env.scene.dataset.habitat.export import export_habitat
from objnav_env.scene.dataset.habitat.importer import import_habitat
from objnav_env.scene.io.scenes import load_scene
from objnav_env.scene.spec import SceneError

ROOT = Path(__file__).resolve().parents[1]
#: Seconds one case may take before it counts as a hang.
HANG_S = 20
FAST_EXAMPLES = 25
SLOW_EXAMPLES = 400
#: The shipped results file whose trimmed copy seeds the ``--resume`` cases.
RESULTS_SEED = ROOT / "docs" / "results" / "shortest_path_noisy.json"


@functools.cache
def _quiet_parser():
    import argparse

    class Quiet(argparse.ArgumentParser):
        def error(self, message: str):  # the refusal without its usage lines
            raise SystemExit(f"evaluate.py: error: {message}")

    return Quiet(prog="evaluate.py")


def _resume_results(path: Path) -> None:
    """``evaluate.py --resume path`` up to its first episode: the results file read and checked
    against the evaluation that wrote the seed (a refusal is ``parser.error``'s exit)."""
    import argparse

    from objnav_env.pipelines import evaluate

    args = argparse.Namespace(policy="shortest_path", perception="noisy", tuning="shortest_path")
    args.checkpoint = None
    settings = json.loads(RESULTS_SEED.read_text())["settings"]
    evaluate._finished_records(_quiet_parser(), path, args, settings)


def _resume_log(path: Path) -> None:
    """An episode log as ``evaluate.py --out X --resume`` reads it: parsed, then its header
    checked against the seed's own."""
    header, _ = read_log(path)
    check_header(path, header, _LOG_HEADER)


def _env_options(path: Path) -> None:
    """A JSON object of env options as ``gymnasium.make(..., **options)`` validates them."""
    options = json.loads(path.read_bytes())
    if not isinstance(options, dict) or not all(isinstance(k, str) for k in options):
        raise ValueError("env options are a JSON object of option names")
    EnvConfig.from_kwargs(**options)


_LOG_HEADER = {"policy": "shortest_path", "perception": "noisy", "episodes": 3}


@dataclasses.dataclass(frozen=True)
class Target:
    """One reader under fuzzing.

    Attributes:
        name: the case-table id.
        seed: the file the cases mutate (written by ``make_seed`` into the template folder).
        load: the reader, given the mutated file's path.
        errors: what the reader documents raising for bad input.
        structural: mutate the decoded JSON (True) or the bytes (False) of the seed.
    """

    name: str
    seed: str
    load: Callable[[Path], Any]
    errors: tuple[type[BaseException], ...]
    structural: bool


_SCENE_ERRORS = (SceneError, UnsafeInputError)
FUZZ_TARGETS: tuple[Target, ...] = (
    Target("episode file, bytes", "episodes.json", load_episodes, _SCENE_ERRORS, False),
    Target("episode file, values", "episodes.json", load_episodes, _SCENE_ERRORS, True),
    Target("Habitat split, bytes", "habitat.json.gz", import_habitat, _SCENE_ERRORS, False),
    Target("Habitat split, values", "habitat.json.gz", import_habitat, _SCENE_ERRORS, True),
    Target("mesh manifest, bytes", "manifest.json", load_scene, _SCENE_ERRORS, False),
    Target("mesh manifest, values", "manifest.json", load_scene, _SCENE_ERRORS, True),
    Target("scene file, values", "scene.json", load_scene, _SCENE_ERRORS, True),
    Target(
        "PPO checkpoint, bytes", "checkpoint.zip", PPOPolicy.check_checkpoint, (ValueError,), False
    ),
    Target(
        "results file to --resume, bytes", "results.json", _resume_results, (SystemExit,), False
    ),
    Target(
        "results file to --resume, values", "results.json", _resume_results, (SystemExit,), True
    ),
    Target(
        "episode log to --resume, bytes",
        "results.episodes.jsonl",
        _resume_log,
        (ValueError,),
        False,
    ),
    Target(
        "run settings.json, bytes",
        "settings.json",
        PPOSettings.load,
        (ValueError,),
        False,
    ),
    Target(
        "run settings.json, values",
        "settings.json",
        PPOSettings.load,
        (ValueError,),
        True,
    ),
    Target("env options, values", "options.json", _env_options, (ValueError,), True),
    Target(
        "PPO checkpoint, pickles", "checkpoint.zip", PPOPolicy.check_checkpoint, (ValueError,), True
    ),
)


def _make_templates(folder: Path) -> None:
    """The seed files, and the meshes a manifest names, in ``folder``."""
    shipped = load_episodes(ROOT / "scenes" / "val" / "episodes.json")
    episodes = shipped.episodes[:3]
    scenes = {episode.scene for episode in episodes}
    small = EpisodeSet(
        shipped.split, {name: shipped.goals[name] for name in scenes}, tuple(episodes)
    )
    save_episodes(small, folder / "episodes.json")
    written = export_habitat(small, folder / "habitat", meshes=False)
    split = json.loads(gzip.decompress(written[0].read_bytes()))
    for content in written[1:]:
        document = json.loads(gzip.decompress(content.read_bytes()))
        split["episodes"] += document["episodes"]
        split.setdefault("goals_by_category", {}).update(document.get("goals_by_category", {}))
    (folder / "habitat.json.gz").write_bytes(gzip.compress(json.dumps(split).encode(), mtime=0))
    shutil.rmtree(folder / "habitat")
    shutil.copy(ROOT / "scenes" / "val" / "val_000.json", folder / "scene.json")
    floor = trimesh.creation.box(extents=(6.0, 6.0, 0.02))
    floor.apply_translation((3.0, 3.0, -0.01))
    floor.export(folder / "floor.obj")
    chair = trimesh.creation.box(extents=(0.5, 0.5, 0.9))
    chair.apply_translation((0.0, 0.0, 0.45))
    chair.export(folder / "chair.glb")
    manifest = {
        "format": "objnav_env.mesh_scene",
        "version": 1,
        "name": "flat",
        "meshes": [
            {"file": "floor.obj", "category": "floor"},
            {"file": "chair.glb", "category": "chair", "position": [2.0, 2.0, 0.0], "up": "y"},
        ],
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    shutil.copy(CHECKPOINT_DIR / "ppo_belief.zip", folder / "checkpoint.zip")
    results = json.loads(RESULTS_SEED.read_text())
    results["episodes"] = {key: value[:3] for key, value in results["episodes"].items()}
    (folder / "results.json").write_text(json.dumps(results))
    lines = [json.dumps({"header": _LOG_HEADER})]
    keys = [key.split("/", 2)[2] for key in results["episodes"]]
    for index in range(3):
        records = {k: v[index] for k, v in zip(keys, results["episodes"].values())}
        lines.append(json.dumps({"index": index, "records": records}))
    (folder / "results.episodes.jsonl").write_text("\n".join(lines) + "\n")
    shutil.copy(ROOT / "training_runs" / "ppo_loop" / "settings.json", folder / "settings.json")
    options = {"perception": "noisy", "task": {"max_steps": 500, "found_radius": 1.0}, "width": 160}
    (folder / "options.json").write_text(json.dumps(options))
    (folder.parent / "outside.obj").write_bytes((folder / "floor.obj").read_bytes())


@pytest.fixture(scope="module")
def templates(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("fuzz") / "templates"
    folder.mkdir()
    _make_templates(folder)
    return folder


# --------------------------------------------------------------------------- mutations
_NASTY_STRINGS = (
    "../outside.obj",
    "/etc/hostname",
    "floor.obj/..",
    "",
    ".",
    "\x00",
    "a" * 300,
    "chair.glb",
    "file:///etc/passwd",
)
_json_leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(_NASTY_STRINGS),
)
_json = st.recursive(
    _json_leaf,
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4)
    ),
    max_leaves=12,
)

_byte_edits = st.lists(
    st.tuples(st.sampled_from(["flip", "insert", "delete"]), st.floats(0, 1), st.integers(0, 255)),
    min_size=1,
    max_size=8,
)


def _edit_bytes(raw: bytes, edits: list, truncate: float | None) -> bytes:
    data = bytearray(raw)
    for kind, where, value in edits:
        at = min(int(where * len(data)), max(len(data) - 1, 0))
        if kind == "flip" and data:
            data[at] ^= value or 1
        elif kind == "insert":
            data.insert(at, value)
        elif data:
            del data[at]
    if truncate is not None:
        data = data[: int(truncate * len(data))]
    return bytes(data)


def _paths(document: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path into a decoded JSON document (the root included)."""
    found = [prefix]
    if isinstance(document, dict):
        for key, value in document.items():
            found += _paths(value, (*prefix, key))
    elif isinstance(document, list):
        for index, value in enumerate(document[:6]):
            found += _paths(value, (*prefix, index))
    return found


def _replace(document: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    copy = dict(document) if isinstance(document, dict) else list(document)
    copy[head] = _replace(document[head], rest, value)
    return copy


def _mutated_checkpoint(raw: bytes, choice: random.Random, edits: list, soup: bytes) -> bytes:
    """The checkpoint with one pickle of its ``data`` edited (or replaced by opcode soup)."""
    with zipfile.ZipFile(_bytes_io(raw)) as archive:
        members = [(info, archive.read(info)) for info in archive.infolist()]
    out = _bytes_io()
    with zipfile.ZipFile(out, "w") as crafted:
        for info, content in members:
            if info.filename == "data":
                data = json.loads(content)
                keys = sorted(
                    k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v
                )
                key = choice.choice(keys)
                payload = base64.b64decode(data[key][":serialized:"])
                payload = soup if choice.random() < 0.3 else _edit_bytes(payload, edits, None)
                data[key] = {":serialized:": base64.b64encode(payload).decode()}
                content = json.dumps(data).encode()
            crafted.writestr(info, content)
    return out.getvalue()


def _bytes_io(raw: bytes = b""):
    import io

    return io.BytesIO(raw)


@st.composite
def _case(draw, target: Target, seed: bytes) -> bytes:
    """The bytes of one fuzzed file for ``target``, from ``seed``'s bytes."""
    if target.name.startswith("PPO checkpoint"):
        if not target.structural:
            return _edit_bytes(seed, draw(_byte_edits), draw(st.none() | st.floats(0, 1)))
        choice = random.Random(draw(st.integers(0, 2**32)))
        return _mutated_checkpoint(seed, choice, draw(_byte_edits), draw(st.binary(max_size=64)))
    packed = seed[:2] == b"\x1f\x8b"
    text = gzip.decompress(seed) if packed else seed
    if target.structural:
        document = json.loads(text)
        where = draw(st.sampled_from(_paths(document)))
        text = json.dumps(_replace(document, where, draw(_json))).encode()
    else:
        text = _edit_bytes(text, draw(_byte_edits), draw(st.none() | st.floats(0, 1)))
    if draw(st.booleans()) != packed:  # sometimes the other way round
        return text
    return gzip.compress(text, mtime=0)


# --------------------------------------------------------------------------- the check
class Hang(Exception):
    """A case ran past :data:`HANG_S`."""


def _on_alarm(signum, frame):
    raise Hang(f"a case ran past {HANG_S} s")


def _tree(folder: Path) -> dict[str, tuple[int, int] | None]:
    """Every entry under ``folder``: a file's size and modification time, a folder's name."""
    return {
        str(path.relative_to(folder)): None
        if path.is_dir() and not path.is_symlink()
        else (path.lstat().st_size, path.lstat().st_mtime_ns)
        for path in folder.rglob("*")
    }


#: Per target name, how its cases ended: ``"loaded"`` or the error type that refused them.
OUTCOMES: dict[str, Counter] = {}


def _run_case(target: Target, templates: Path, content: bytes) -> None:
    """One case, run in the empty working directory ``templates/../cwd``."""
    watched = {folder: _tree(folder) for folder in (templates.parent, Path.cwd())}
    case = templates / ("case_" + target.seed)  # beside the meshes a manifest names
    case.write_bytes(content)
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(HANG_S)
    outcome = OUTCOMES.setdefault(target.name, Counter())
    try:
        target.load(case)
        outcome["loaded"] += 1
    except target.errors as error:
        assert "Traceback" not in str(error)
        outcome[type(error).__name__] += 1
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        case.unlink()
    for folder, before in watched.items():
        assert _tree(folder) == before, f"{target.name}: the reader wrote in {folder}"


def _fuzz(target: Target, templates: Path, examples: int, derandomize: bool) -> None:
    seed = (templates / target.seed).read_bytes()
    empty = templates.parent / "cwd"
    empty.mkdir(exist_ok=True)
    here = Path.cwd()
    os.chdir(empty)  # a reader that writes beside where it runs shows up there
    OUTCOMES.pop(target.name, None)
    try:
        _run(target, templates, seed, examples, derandomize)
    finally:
        os.chdir(here)
    outcomes = OUTCOMES[target.name]
    print(f"{target.name}: {sum(outcomes.values())} cases, {dict(outcomes)}")  # shown with -s
    assert sum(outcomes.values()) >= examples  # every case ran (shrinking may add more)


def _run(target: Target, templates: Path, seed: bytes, examples: int, derandomize: bool) -> None:
    """``examples`` hypothesis cases of ``target`` mutating ``seed``."""

    @settings(
        max_examples=examples,
        derandomize=derandomize,
        database=None,
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(_case(target, seed))
    def run(content: bytes) -> None:
        _run_case(target, templates, content)

    run()


@pytest.mark.parametrize("target", FUZZ_TARGETS, ids=[t.name for t in FUZZ_TARGETS])
def test_fuzzed_inputs_load_or_are_refused_by_the_readers_own_errors(target, templates):
    """The seeded fast subset: the same cases every run."""
    _fuzz(target, templates, FAST_EXAMPLES, derandomize=True)


@pytest.mark.slow
@pytest.mark.parametrize("target", FUZZ_TARGETS, ids=[t.name for t in FUZZ_TARGETS])
def test_many_random_fuzzed_inputs(target, templates):
    _fuzz(target, templates, SLOW_EXAMPLES, derandomize=False)


def test_the_seeds_load(templates):
    """Unmutated, every seed loads: the cases start from valid files."""
    for target in FUZZ_TARGETS:
        target.load(templates / target.seed)
    assert os.listdir(templates)  # and the templates are there


def _results_with_rows(templates: Path, rows: list) -> bytes:
    document = json.loads((templates / "results.json").read_text())
    document["rows"] = rows
    return json.dumps(document).encode()


#: The inputs with which fuzzing found a foreign exception, each fixed: (reader, file bytes).
FOUND_BY_FUZZING: dict[str, tuple[str, Callable[[Path], bytes]]] = {
    "manifest path with a NUL byte": (
        "mesh manifest, values",
        lambda t: json.dumps(
            {**json.loads((t / "manifest.json").read_text()), "meshes": [{"file": "a\x00b"}]}
        ).encode(),
    ),
    "results row that is null": (
        "results file to --resume, values",
        lambda t: _results_with_rows(t, [None]),
    ),
    "results row whose method is a number": (
        "results file to --resume, values",
        lambda t: _results_with_rows(t, [{"method": 3}]),
    ),
    "results row of an unknown method": (
        "results file to --resume, values",
        lambda t: _results_with_rows(t, [{"method": "nonesuch"}]),
    ),
    "PPO settings that are a list": ("run settings.json, values", lambda t: b"[1, 2]"),
    "PPO settings with a list for a number": (
        "run settings.json, values",
        lambda t: json.dumps({"learning_rate": [1]}).encode(),
    ),
}


@pytest.mark.parametrize("case", sorted(FOUND_BY_FUZZING))
def test_what_fuzzing_found_stays_refused_by_the_readers_own_error(case, templates, monkeypatch):
    name, content = FOUND_BY_FUZZING[case]
    (templates.parent / "cwd").mkdir(exist_ok=True)
    monkeypatch.chdir(templates.parent / "cwd")  # as _fuzz runs its cases
    target = next(t for t in FUZZ_TARGETS if t.name == name)
    OUTCOMES.pop(target.name, None)
    _run_case(target, templates, content(templates))
    assert sum(OUTCOMES[target.name].values()) >= 1
    assert OUTCOMES[target.name].get("loaded", 0) == 0
