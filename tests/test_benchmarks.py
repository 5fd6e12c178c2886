"""Every script in benchmarks/ runs its ``--quick`` mode (a few steps, the same code paths)
and prints its table.

The scripts are found by globbing ``benchmarks/*.py``, so a new one is tested without an edit
here: it needs a ``--quick`` flag, and it should print a table (two lines or more, numbers in
them) unless :data:`PRINTS` names what it must say.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
BENCHMARKS = ROOT / "benchmarks"
SCRIPTS = sorted(p.name for p in BENCHMARKS.glob("*.py") if not p.name.startswith("_"))

# script → a line of its table that the quick run must print
PRINTS: dict[str, str] = {
    "gzip_bomb.py": "per GiB of bomb",
    "methods.py": "all methods / one method:",
    "miniworld_peer.py": "env steps per second",
    "perception_speed.py": "ratio to render",
    "plot_performance.py": "wrote ",
    "performance.py": "PPO training (default PPOSettings), 2 envs",
    "ppo_scaling.py": "hours for 20 M steps",
    "ppo_settings.py": "128px_patch4 / scratch:",
    "ppo_throughput.py": "2 envs / 1 env:",
    "ray_evaluation.py": "identical results: True",
    "revisions.py": "new / base",
    "rllib_throughput.py": "2 / 1 runners:",
    "scene_switch.py": "another apartment / same apartment:",
    "step_throughput.py": "env steps per second",
}

# script → modules it needs (optional extras of pyproject.toml: ray, rllib, peer)
NEEDS: dict[str, tuple[str, ...]] = {
    "miniworld_peer.py": ("miniworld",),
    "ray_evaluation.py": ("ray",),
    "rllib_throughput.py": ("ray", "ray.rllib"),
}

# script → why its quick mode is only run with `pytest -m slow`
SLOW: dict[str, str] = {
    "performance.py": "every row of the performance table, quick (~75 s on 2 cores); its --help runs by default "
    "(tests/test_documented_commands.py)",
    "ray_evaluation.py": "starts a local Ray (~25 s on 2 cores) before its two tiny tasks",
    "rllib_throughput.py": "starts Ray and builds two RLlib PPO algorithms (~45 s on 2 cores)",
    "revisions.py": "a git worktree and two env processes (~15 s); its parsing is tested by default",
    # the CPU-minute budget of the default suite (make test's last line) leaves these out:
    "ppo_settings.py": "trains PPO once per setting (~35 s of both cores); ppo_throughput runs by default",
    "ppo_scaling.py": "trains PPO at two env counts (~20 s of both cores); ppo_throughput runs by default",
}


def _params() -> list:
    return [
        pytest.param(name, marks=pytest.mark.slow) if name in SLOW else name for name in SCRIPTS
    ]


def _missing(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is None
    except ModuleNotFoundError:  # a parent package is missing
        return True


def test_scripts_are_found():
    assert {"performance.py", "miniworld_peer.py", "step_throughput.py"} <= set(SCRIPTS)
    assert set(SLOW) <= set(SCRIPTS) and set(PRINTS) <= set(SCRIPTS)


@pytest.mark.parametrize("script", _params())
def test_quick_mode_runs(script):
    for module in NEEDS.get(script, ()):
        if _missing(module):
            pytest.skip(f"{script} needs {module}")
    environment = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / script), "--quick"],
        cwd=ROOT,
        env=environment,
        check=False,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    lines = [line for line in done.stdout.splitlines() if line.strip()]
    if script in PRINTS:
        assert PRINTS[script] in done.stdout, done.stdout[-3000:]
    else:
        assert len(lines) >= 2 and any(ch.isdigit() for line in lines for ch in line), done.stdout[
            -3000:
        ]
    if (
        script == "performance.py"
        and not _missing("miniworld")
        and "every renderer='gl' row" not in done.stdout
    ):
        (peer,) = [line for line in lines if "ratio to Miniworld's" in line]
        assert "skipped" not in peer, peer


def test_revisions_reads_named_metrics_and_table_rows():
    spec = importlib.util.spec_from_file_location("revisions", BENCHMARKS / "revisions.py")
    revisions = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(revisions)
    output = "scratch: 297.1 PPO steps/s\n128px_patch4: 201.3 PPO steps/s\nstep 2.0 ms\n"
    rows = revisions.metrics(
        revisions.re.compile(r"(?P<name>\w+): (?P<value>[\d.]+) PPO steps/s"), output
    )
    assert rows == {"scratch": 297.1, "128px_patch4": 201.3}
    assert revisions.metrics(revisions.re.compile(r"step ([\d.]+) ms"), output) == {"value": 2.0}
    named = revisions.metrics(revisions.re.compile(r"step (?P<step_ms>[\d.]+)"), output)
    assert named == {"step_ms": 2.0}
    assert revisions.metrics(revisions.re.compile(r"nothing (\d+)"), output) == {}
