"""The installed commands' entry points: each imports its command module, then runs its
``main``. A command's imports (torch, SB3, PyBullet) take seconds, and Ctrl-C during them
ends the command in one line, not a ``KeyboardInterrupt`` traceback through the import
machinery, as it does once the command runs (:mod:`objnav_env.pipelines._stop`).

The commands a user runs are installed one by one (``objnav-evaluate`` is
``objnav_env.pipelines._launch:evaluate``); the rest come in :data:`GROUPS` of subcommands
(``objnav-fit perception`` runs ``objnav_env.pipelines.fit_perception``). Every command module
is also ``python -m objnav_env.pipelines.<name>`` (``python -m objnav_env.pipelines`` lists them).
"""

from __future__ import annotations

import importlib
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from objnav_env.pipelines._stop import StopRequest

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
            raise SystemExit(StopRequest().exit_code)  # SIGINT's, 130
        module.main(argv)

    launch.__name__ = launch.__qualname__ = name
    return launch


#: Installed command groups: ``objnav-<group> <subcommand>`` runs command module ``name``.
GROUPS: dict[str, dict[str, str]] = {
    "dataset": {
        "build": "build_dataset",
        "verify": "verify_dataset",
        "habitat": "habitat",
        "draw": "draw_apartment",
        "render": "render_frames",
    },
    "fit": {"perception": "fit_perception", "stubborn": "fit_stubborn", "found": "train_found"},
    "perception": {"train": "train_perception", "calibrate": "calibrate_perception"},
    "ppo": {"imitation": "ppo_imitation", "card": "ppo_card"},
}


def group_launcher(group: str) -> Callable[..., None]:
    """The entry point of ``objnav-<group>``: its first argument picks the subcommand."""
    members = GROUPS[group]

    def launch(argv: list[str] | None = None) -> None:
        argv = list(sys.argv[1:] if argv is None else argv)
        program = f"objnav-{group}"
        from objnav_env.pipelines.__main__ import commands

        summaries = commands()
        listing = "\n".join(
            f"  {sub:12s} {summaries.get(module, '')} (python -m objnav_env.pipelines.{module})"
            for sub, module in members.items()
        )
        if not argv or argv[0] in ("-h", "--help"):
            stream = sys.stdout if argv else sys.stderr
            stream.write(
                f"usage: {program} {{{','.join(members)}}} [options]\n\nsubcommands "
                f"(`{program} <subcommand> --help` for each):\n{listing}\n"
            )
            raise SystemExit(0 if argv else 2)
        if argv[0] not in members:
            sys.stderr.write(
                f"{program}: error: unknown subcommand {argv[0]!r}; known: {', '.join(members)}\n"
            )
            raise SystemExit(2)
        sys.argv = [f"{program} {argv[0]}", *argv[1:]]  # argparse names the command as typed
        launcher(members[argv[0]])(argv[1:])

    launch.__name__ = launch.__qualname__ = f"{group}_group"
    return launch


def __getattr__(name: str) -> Callable[..., None]:
    if name.endswith("_group") and name.removesuffix("_group") in GROUPS:
        return group_launcher(name.removesuffix("_group"))
    return launcher(name)
