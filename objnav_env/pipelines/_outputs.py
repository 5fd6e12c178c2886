"""Where the offline commands write: only where they are told.

The package ships data that commands can regenerate (perception weights and calibration,
tuned parameters, Stubborn's classifiers, learned found decisions, PPO checkpoints). A command
replaces a shipped file only when given ``--update-shipped``; otherwise it writes to its
``--out`` or, without one, to a default outside the package: under ``results/`` in the working
directory (git-ignored), or into the run folder for ``ppo_card``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: The flag that lets a command replace shipped files.
UPDATE_SHIPPED = "--update-shipped"

#: Where a command writes by default (relative to the working directory).
RESULTS_DIR = Path("results")


def add_update_shipped(parser: argparse.ArgumentParser, shipped: str) -> None:
    """Add ``--update-shipped`` to ``parser``.

    Args:
        parser: the command's parser.
        shipped: what the flag replaces, for the help text (e.g. "tuned/<perception>.json").
    """
    parser.add_argument(
        UPDATE_SHIPPED,
        action="store_true",
        help=f"replace the shipped {shipped} (default: write to --out or its default)",
    )


def output_path(
    parser: argparse.ArgumentParser,
    out: Path | None,
    update_shipped: bool,
    shipped: Path,
    default: Path,
) -> Path:
    """The file or folder a command writes to.

    Args:
        parser: the command's parser (a conflict is reported through it, exit status 2).
        out: the command's ``--out``, or None.
        update_shipped: whether ``--update-shipped`` was given.
        shipped: the shipped location, written only with ``update_shipped``.
        default: where to write without ``--out`` and ``--update-shipped``.

    Returns:
        ``shipped`` with ``--update-shipped``, else ``out`` when given, else ``default``.
    """
    if update_shipped and out is not None:
        parser.error(f"--out and {UPDATE_SHIPPED} exclude each other")
    if update_shipped:
        return shipped
    return out if out is not None else default


def refuse_path_under_a_file(
    parser: argparse.ArgumentParser, flag: str, path: Path | None, folder: bool = False
) -> None:
    """Refuse (through ``parser``) an output ``path`` one of whose folders (with ``folder``: or
    itself) is a regular file, which would end in a ``FileExistsError`` traceback when the
    command writes."""
    if path is None:
        return
    path = Path(path)
    for parent in (path, *path.parents) if folder else path.parents:
        if parent.is_file():
            parser.error(f"{flag} {path}: {parent} is a file, not a folder")
