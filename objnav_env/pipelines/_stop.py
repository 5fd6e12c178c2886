"""Graceful stops: Ctrl-C (SIGINT) and SIGTERM end a command with one line, not a traceback.

A command runs its work inside ``with StopRequest() as stopped:``, catches
``KeyboardInterrupt``, prints what was kept and how to go on, and exits with
``stopped.exit_code`` (130 for SIGINT, 143 for SIGTERM, the shell's conventions).
"""

from __future__ import annotations

import signal
from typing import Any


class StopRequest:
    """While active, SIGTERM stops the run as Ctrl-C (SIGINT) does; remembers which came, for
    the conventional exit code (128 + the signal number)."""

    def __init__(self) -> None:
        self.signal_name = "SIGINT"
        self._previous: Any = None

    @property
    def exit_code(self) -> int:
        return 128 + int(getattr(signal, self.signal_name))

    def _on_term(self, signum: int, frame: Any) -> None:
        del signum, frame
        self.signal_name = "SIGTERM"
        raise KeyboardInterrupt

    def __enter__(self) -> StopRequest:
        self._previous = signal.signal(signal.SIGTERM, self._on_term)
        return self

    def __exit__(self, *exc: object) -> None:
        signal.signal(signal.SIGTERM, self._previous)
