"""The installed commands' entry points: each imports its command module, then runs its
``main``. A command's imports (torch, SB3, PyBullet) take seconds, and Ctrl-C during them
ends the command in one line, not a ``KeyboardInterrupt`` traceback through the import
machinery, as it does once the command runs (:mod:`objnav_env.pipelines._stop`).

``objnav-evaluate`` is ``objnav_env.pipelines._launch:evaluate``: any name of a command module
of :mod:`objnav_env.pipelines` (``python -m objnav_env.pipelines`` lists them) gives its
launcher.
"""

from __future__ import annotations

import importlib
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

_PIPELINES = Path(__file__).parent


def launcher(name: str) -> Callable[..., None]:
    """The entry point of command module ``name`` (``evaluate``, ``tune_methods``, ...)."""
    if name.startswith("_") or not (_PIPELINES / f"{name}.py").is_file():
        raise AttributeError(f"no command {name!r} in objnav_env.pipelines")

    def launch(argv: list[str] | None = None) -> None:
        interrupted: list[bool] = []

        def on_interrupt(signum: int, frame: Any) -> None:
            del signum, frame
            interrupted.append(True)
            raise KeyboardInterrupt

        # Some imports catch every exception, KeyboardInterrupt too, and go on: remember it.
        previous = signal.signal(signal.SIGINT, on_interrupt)
        try:
            module = importlib.import_module(f"objnav_env.pipelines.{name}")
        except KeyboardInterrupt:
            interrupted.append(True)
        finally:
            signal.signal(signal.SIGINT, previous)
        if interrupted:
            program = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else name
            sys.stderr.write(f"{program}: stopped by SIGINT while starting; nothing was done\n")
            raise SystemExit(128 + int(signal.SIGINT))
        module.main(argv)

    launch.__name__ = launch.__qualname__ = name
    return launch


def __getattr__(name: str) -> Callable[..., None]:
    return launcher(name)
