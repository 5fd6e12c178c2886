"""Renamed parts of the Python API: the old name keeps working for one release, with a warning.

(The command-line flags have their own warning on stderr, ``pipelines/_flags.py``.)
"""

from __future__ import annotations

import warnings


def warn_renamed(old: str, new: str, stacklevel: int = 2, kind: str = "name") -> None:
    """Warn that ``old`` is now ``new`` and goes in the next release (``DeprecationWarning``).

    Args:
        old: the old name as the user wrote it.
        new: the name to use instead.
        stacklevel: as for :func:`warnings.warn`, counted from the caller of this function.
        kind: what was renamed ("name", "module"), for the message.
    """
    warnings.warn(
        f"{old} is now {new}; the old {kind} goes in the next release",
        DeprecationWarning,
        stacklevel=stacklevel + 1,
    )
