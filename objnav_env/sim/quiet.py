"""Keep pybullet's native banners out of the process's output.

pybullet's C code prints ``pybullet build time: ...`` (stderr) when it is imported and
``argv[0]=`` (stdout) for every client it connects, straight to the file descriptors, past
``sys.stdout``: vectorised or repeated runs fill the terminal (or a pipe someone parses)
with them.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_LIBC = ctypes.CDLL(None)


@contextmanager
def native_output_silenced(descriptors: tuple[int, ...] = (1,)) -> Iterator[None]:
    """Send what is written to ``descriptors`` (1 = stdout, 2 = stderr) to ``/dev/null``
    inside the block.

    Python's streams are flushed first and C's ``stdio`` buffers before the descriptors are
    restored, so nothing written before or after the block is lost or reordered; an
    exception raised inside is reported after the block, where stderr is back. Does nothing
    where a descriptor cannot be duplicated (e.g. a process without stdout).
    """
    try:
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        saved = [os.dup(fd) for fd in descriptors]
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        with open(os.devnull, "wb") as devnull:
            for fd in descriptors:
                os.dup2(devnull.fileno(), fd)
        yield
    finally:
        _LIBC.fflush(None)
        for fd, copy in zip(descriptors, saved):
            os.dup2(copy, fd)
            os.close(copy)
