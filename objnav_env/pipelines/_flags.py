"""Renamed command-line flags: the old name keeps working for one release, with a warning."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any


class RenamedFlag(argparse.Action):
    """Stores the value like ``store``; given under an old name, it warns on stderr."""

    def __init__(
        self, option_strings: Sequence[str], dest: str, old: Sequence[str] = (), **kwargs: Any
    ):
        self.old = tuple(old)
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        if option_string in self.old:
            print(
                f"{parser.prog}: warning: {option_string} is now {self.option_strings[0]}; "
                "the old name goes in the next release",
                file=sys.stderr,
            )
        setattr(namespace, self.dest, values)


def add_renamed(
    parser: argparse.ArgumentParser, new: str, old: str, **kwargs: Any
) -> argparse.Action:
    """``parser.add_argument(new, ...)`` that also takes ``old`` (hidden from the help's
    first name, warned about when used); the value lands under the new name."""
    kwargs.setdefault("dest", new.lstrip("-").replace("-", "_"))
    kwargs.setdefault("metavar", new.lstrip("-").replace("-", "_").upper())
    return parser.add_argument(new, old, action=RenamedFlag, old=(old,), **kwargs)
