"""One benchmark on two revisions of the code, taking turns: a speed-up measured in one run.

``python benchmarks/revisions.py --base REV -- CMD ...`` measures a change on one machine in one
run.

The machines this project is measured on change speed from minute to minute (other tenants),
so a before/after pair taken minutes apart can differ by 2× with no code change. This script
checks ``REV`` out into a temporary git worktree and runs ``CMD`` (from the checkout's root)
``--rounds`` times on each side, alternating base and working tree, with ``PYTHONPATH``
pointing the base runs at the worktree's ``objnav_env``. ``PYTHONSAFEPATH`` is set, so that a
script in the checkout's root (``evaluate.py``) does not import the working tree's package
through its own folder, and ``benchmarks/`` is on the path for its scripts' imports of each
other. From each run's output it takes the numbers that ``--metric`` (a regular expression
with named groups, or one unnamed group) matches, and prints each metric's median on both
sides and their ratio.

Without a command it times the env step of the shipped PPO recipe
(``benchmarks/step_throughput.py --recipe agents/ppo/scratch.json``), e.g. before and after the
last commit: ``python benchmarks/revisions.py --base HEAD~1 --rounds 5``. Another benchmark::

    python benchmarks/revisions.py --base HEAD~1 \\
        --metric '(?P<name>\\w+): (?P<value>[\\d.]+) PPO steps/s' -- python benchmarks/ppo_settings.py

``--quick``: one round of the default benchmark's quick mode (a smoke test).
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: What runs without a command: the env step of the shipped PPO recipe, milliseconds.
DEFAULT_COMMAND = ["benchmarks/step_throughput.py", "--recipe", "agents/ppo/scratch.json"]
DEFAULT_METRIC = r"perception\s+(?P<step_ms>[\d.]+)"


def metrics(pattern: re.Pattern[str], output: str) -> dict[str, float]:
    """Every named group (or the one unnamed group, as ``value``) of each match, as floats; a
    pattern with groups ``name`` and ``value`` names each match's value by its ``name`` text
    (one pattern for a table's rows). A name matched more than once keeps the last match."""
    found: dict[str, float] = {}
    for match in pattern.finditer(output):
        groups = match.groupdict() or {"value": match.group(1)}
        if set(groups) == {"name", "value"}:
            groups = {groups["name"]: groups["value"]}
        found.update({name: float(text) for name, text in groups.items() if text is not None})
    return found


def environment(base: Path | None) -> dict[str, str]:
    """The environment of a run: the base worktree's package first on the path (None: the
    working tree's, as installed), no script folder prepended, ``benchmarks/`` importable."""
    env = dict(os.environ)
    paths = ([str(base)] if base is not None else []) + [str(ROOT / "benchmarks")]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env["PYTHONSAFEPATH"] = "1"
    return env


def package_folder(base: Path | None) -> Path:
    """Where ``objnav_env`` is imported from in a run's environment."""
    probe = [sys.executable, "-c", "import objnav_env; print(objnav_env.__file__)"]
    found = subprocess.run(probe, cwd=ROOT, env=environment(base), capture_output=True, text=True)
    return Path(found.stdout.strip()).parent


def run(command: list[str], base: Path | None) -> str:
    done = subprocess.run(command, cwd=ROOT, env=environment(base), capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return done.stdout + done.stderr


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="HEAD", help="the revision to compare against")
    parser.add_argument("--rounds", type=int, default=3, help="runs on each side")
    parser.add_argument(
        "--metric", help="regular expression with named groups (default: the env step's ms)"
    )
    parser.add_argument("--quick", action="store_true", help="one quick round (a smoke test)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- CMD ARGS...")
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        command = [sys.executable, *DEFAULT_COMMAND] + (["--quick"] if args.quick else [])
        args.metric = args.metric or DEFAULT_METRIC
    elif args.metric is None:
        parser.error("--metric is needed with a command of your own")
    if args.quick:
        args.rounds = 1
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    pattern = re.compile(args.metric)
    with tempfile.TemporaryDirectory(prefix="objnav-base-") as scratch:
        tree = Path(scratch) / "tree"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(tree), args.base],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            for side, base, expected in (("base", tree, tree), ("new", None, ROOT)):
                if package_folder(base) != expected / "objnav_env":
                    raise SystemExit(f"the {side} runs would not import {expected / 'objnav_env'}")
            samples: dict[str, dict[str, list[float]]] = {"base": {}, "new": {}}
            for round_index in range(args.rounds):
                for side, base in (("base", tree), ("new", None)):
                    found = metrics(pattern, run(command, base))
                    if not found:
                        raise SystemExit(f"--metric matched nothing in the {side} run's output")
                    for name, value in found.items():
                        samples[side].setdefault(name, []).append(value)
                    shown = ", ".join(f"{k} {v:g}" for k, v in found.items())
                    print(f"round {round_index + 1} {side}: {shown}", flush=True)
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, capture_output=True
            )
    print(f"medians over {args.rounds} rounds (base = {args.base}, new = working tree):")
    for name in samples["base"]:
        before = statistics.median(samples["base"][name])
        after = statistics.median(samples["new"].get(name, [float("nan")]))
        print(f"  {name}: base {before:g}, new {after:g}, new / base {after / before:.2f}")


if __name__ == "__main__":
    sys.exit(main())
