"""Check the import contracts of pyproject.toml (``[tool.importlinter]``) on the installed layout.

``objnav_env.agents`` ships from the repository's top-level ``agents/`` folder
(``[tool.setuptools.package-dir]``), which import-linter cannot see inside ``objnav_env/``.
This script copies both into a temporary folder the way a wheel installs them and runs
``lint-imports`` there, so the contracts cover every module that ships.

Usage::

    python scripts/lint_imports.py      # exit status 0 when every contract is kept
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def stage(target: Path) -> Path:
    """Copy ``objnav_env/`` with ``agents/`` as ``objnav_env/agents/`` under ``target``."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "weights", "tuned", "checkpoints")
    package = target / "objnav_env"
    shutil.copytree(ROOT / "objnav_env", package, ignore=ignore)
    shutil.copytree(ROOT / "agents", package / "agents", ignore=ignore)
    return target


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        staged = stage(Path(tmp))
        env = {**os.environ, "PYTHONPATH": str(staged)}
        command = [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())",
                   "--config", str(ROOT / "pyproject.toml"), "--no-cache"]
        return subprocess.run(command, cwd=staged, env=env).returncode


if __name__ == "__main__":
    raise SystemExit(main())
