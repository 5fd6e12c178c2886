"""Check the import contracts of pyproject.toml (``[tool.importlinter]``) on the installed layout.

``objnav_env.agents`` ships from the repository's top-level ``agents/`` folder
(``[tool.setuptools.package-dir]``), which import-linter cannot see inside ``objnav_env/``.
This script copies both into a temporary folder the way a wheel installs them and runs
``lint-imports`` there, so the contracts cover every module that ships.

Usage::

    python scripts/lint_imports.py      # exit status 0 when every contract is kept
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


#: Data folders the import contracts do not need (left out of the staged copy, or linked).
DATA_FOLDERS = ("weights", "tuned", "checkpoints")


def stage(target: Path, link_data: bool = False) -> Path:
    """Copy ``objnav_env/`` with ``agents/`` as ``objnav_env/agents/`` under ``target``; returns it.

    Args:
        target: the folder to stage into.
        link_data: also symlink the data folders (:data:`DATA_FOLDERS`) and ``scenes/`` into
            the copy, so that the staged package runs, not only imports.
    """
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", *DATA_FOLDERS)
    package = target / "objnav_env"
    shutil.copytree(ROOT / "objnav_env", package, ignore=ignore)
    shutil.copytree(ROOT / "agents", package / "agents", ignore=ignore)
    if link_data:
        (package / "scenes").symlink_to(ROOT / "scenes")
        for top, staged in ((ROOT / "objnav_env", package), (ROOT / "agents", package / "agents")):
            for source in top.rglob("*"):
                if source.is_dir() and source.name in DATA_FOLDERS:
                    (staged / source.relative_to(top)).symlink_to(source)
    return target


def run(staged: Path, capture: bool = False) -> subprocess.CompletedProcess:
    """Run lint-imports with this repository's contracts on a staged tree."""
    env = {**os.environ, "PYTHONPATH": str(staged)}
    command = [sys.executable, "-c", _LINT, str(ROOT / "pyproject.toml"), "--no-cache"]
    return subprocess.run(command, cwd=staged, env=env, capture_output=capture, text=True)


def parse_arguments(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line: no options besides ``--help``."""
    parser = argparse.ArgumentParser(
        description="Check the import contracts of pyproject.toml on the layout a wheel installs.",
        epilog="Exit status 0 when every contract is kept.",
    )
    return parser.parse_args(argv)


def main(capture: bool = False) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as tmp:
        return run(stage(Path(tmp)), capture)


if __name__ == "__main__":
    parse_arguments()
    raise SystemExit(main().returncode)
