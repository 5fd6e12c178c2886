"""Compiled numerical kernels: plain Python loops over numpy arrays, compiled by numba."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

Kernel = TypeVar("Kernel", bound=Callable[..., object])


def compiled(function: Kernel) -> Callable[[], Kernel]:
    """A loader of ``function`` compiled by numba: the first call compiles it (or loads the
    machine code cached on disk beside its module, milliseconds in later processes), later
    calls return the same compiled function.

    Compiled without fast-math and with numpy's error model, so its float64 arithmetic is
    IEEE's, as numpy's: a kernel that does numpy's operations in numpy's order gives the same
    bits. ``nogil``: threads may run it side by side.
    """

    @functools.cache
    def load() -> Kernel:
        import numba

        return numba.njit(cache=True, nogil=True, error_model="numpy")(function)

    return load
