"""The bad-input catalogue: how many malformed inputs of each kind the test suite tries.

``python tests/bad_inputs.py`` prints the table `docs/reliability.md` shows;
``tests/test_bad_inputs.py`` fails when that copy is out of date. Every count is
the length of the case table a parametrized test runs, so each case is a test that passes.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

TESTS = Path(__file__).parent

# (kind, test file, case tables in it, how each case is handled)
ROWS: tuple[tuple[str, str, tuple[str, ...], str], ...] = (
    (
        "Scene files",
        "scene/test_io.py",
        ("BROKEN",),
        "`SceneError` naming the file and the JSON path of the field; no scene is returned",
    ),
    (
        "Mesh manifests",
        "scene/test_io_mesh.py",
        ("BAD_MANIFESTS",),
        "`SceneError` naming the file and the field",
    ),
    (
        "Episode files",
        "scene/test_episodes.py",
        ("BROKEN_FILES",),
        "`SceneError` naming the file and the field",
    ),
    (
        "Episodes their scene cannot run (and broken scene files) at `reset`",
        "scene/test_episodes.py",
        ("BROKEN_AGAINST_SCENE",),
        "`SceneError` before anything changes; the next good `reset` works",
    ),
    (
        "Habitat ObjectNav-v1 files (import)",
        "scene/test_habitat.py",
        ("BAD",),
        "`SceneError` naming the file (split or content file) and the field",
    ),
    (
        "Env options at `gymnasium.make`",
        "envs/test_config_errors.py",
        ("BAD_CONFIGS",),
        "`ValueError` that lists what is allowed; a wrong type or value at any depth of the nested options "
        "names the option, what it expects and what it got (`objnav_env.core.validation`)",
    ),
    (
        "Actions (continuous and discrete)",
        "envs/test_actions.py",
        ("CASES",),
        "`ValueError`, state untouched, the rollout goes on as if the call never happened",
    ),
    (
        "Model weights, calibration, tuned parameters, classifiers, PPO checkpoints",
        "test_artifacts.py",
        ("ARTIFACT_CASES",),
        "`FileNotFoundError` / `ValueError` naming the file and the command that regenerates it",
    ),
    (
        "PPO checkpoints with crafted pickles (code, calls, class attributes, protocol 0)",
        "agents/test_safe_checkpoints.py",
        ("BAD_CHECKPOINTS",),
        "`UnsafeInputError` naming the file, the entry and what was refused; nothing in it runs; "
        "`evaluate.py` and `train.py --init/--resume` refuse it in one line before writing",
    ),
    (
        "Gzip bombs and oversized episode, scene and Habitat files",
        "scene/test_bounded_reads.py",
        ("BOUNDED_READS",),
        "`UnsafeInputError` naming the file, the cap and its override, after at most the cap's "
        "worth of output",
    ),
    (
        "Mesh manifests and mesh files out of bounds (paths and symlinks out of the folder, caps)",
        "scene/test_mesh_limits.py",
        ("BAD_MESH_FILES",),
        "`UnsafeInputError` naming the file, the path or the cap, and the override",
    ),
    (
        "Command runs: a rerun over earlier results, a resume of another run's or a corrupt file, "
        "wrong names and paths (`evaluate.py`, `train.py`, `build_dataset`)",
        "pipelines/test_run_cases.py",
        ("RUN_CASES",),
        "one line, no traceback, naming the file or each differing field and the flag that fixes it "
        "(`--resume`, `--force`, the closest name); no file is changed",
    ),
)


def _load(relative: str) -> ModuleType:
    path = TESTS / relative
    name = "bad_inputs_" + relative.replace("/", "_").removesuffix(".py")
    if name not in sys.modules:
        if str(TESTS) not in sys.path:
            sys.path.insert(0, str(TESTS))  # the test modules import tests/helpers.py
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None, path
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def counts() -> list[tuple[str, int, str, str]]:
    """(kind, number of cases, test file, handling) per row."""
    return [
        (kind, sum(len(getattr(_load(file), table)) for table in tables), f"tests/{file}", handled)
        for kind, file, tables, handled in ROWS
    ]


def report() -> str:
    """The markdown table of :func:`counts`, with a total."""
    rows = counts()
    lines = ["| Bad input | Cases | Handled as | Test |", "|---|---:|---|---|"]
    lines += [f"| {kind} | {n} | {handled} | `{file}` |" for kind, n, file, handled in rows]
    lines.append(
        f"| **Total** | **{sum(n for _, n, _, _ in rows)}** | all handled (each case is a passing test) | |"
    )
    fuzz = _load("test_fuzz_inputs.py")
    targets = len(fuzz.FUZZ_TARGETS)
    lines.append(
        f"| Fuzzed files others share: {targets} readers (episodes, Habitat splits, manifests, scenes, "
        "checkpoints, results and episode logs to `--resume`, run settings, env options), mutated by "
        f"hypothesis | {targets * fuzz.FAST_EXAMPLES:,} seeded + {targets * fuzz.SLOW_EXAMPLES:,} "
        "random (`-m slow`) | the reader's own error or a clean load, within 20 s, nothing written "
        "| `tests/test_fuzz_inputs.py` |"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Print the table (``--help`` says what it is and where it goes)."""
    parser = argparse.ArgumentParser(
        description="Print the bad-input table of docs/reliability.md (the case counts of the test suite).",
        epilog="tests/test_bad_inputs.py fails when the page's copy differs from this output.",
    )
    parser.parse_args(argv)
    print(report())


if __name__ == "__main__":
    main()
