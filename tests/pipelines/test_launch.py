"""The installed commands' launcher: every command has one, and Ctrl-C while a command is
still importing ends it in one line."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import pytest
import tomllib

from helpers import start_stoppable, stop_when_ready
from objnav_env.pipelines import _launch

ROOT = Path(__file__).resolve().parents[2]


def test_every_installed_command_has_a_launcher_and_nothing_else_does():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    for target in scripts.values():
        module, _, name = target.partition(":")
        if module == "objnav_env.pipelines._launch":
            assert callable(getattr(_launch, name))
    with pytest.raises(AttributeError, match="no command"):
        _launch.launcher("no_such_command")
    with pytest.raises(AttributeError):
        _launch.launcher("_stop")  # a helper module, not a command


def test_ctrl_c_while_a_command_starts_is_one_line():
    """Ctrl-C in the first second (torch and PyBullet still importing) used to print a
    ``KeyboardInterrupt`` traceback through the import machinery."""
    process = start_stoppable(
        [sys.executable, str(ROOT / "evaluate.py"), "--episodes", "1", "--no-progress"], ROOT
    )
    started = time.time()
    line = stop_when_ready(process, lambda: time.time() - started > 0.5, signal.SIGINT, 30)
    assert "stopped by SIGINT" in line
