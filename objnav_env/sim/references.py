"""A workaround for pybullet's leaked references to mesh arguments.

pybullet 3.2.x's ``createVisualShape`` and ``createCollisionShape`` take
``vertices=``, ``indices=``, ``uvs=`` and ``normals=`` as nested Python lists and
keep two extra references to every such list they were given (the outer list and
each per-vertex list) that they never release. The lists therefore live as long as the
process: ~600 bytes per vertex, ~10 MB per apartment load here, unbounded over
training runs that switch scenes. (``resetSimulation`` and new clients cannot free
it: the memory is Python's, not Bullet's.)

:func:`call_releasing_references` measures, around one call, how many references
the call added to each list it was passed and releases exactly those, provided the
call added the same number to every list (the signature of the leak, and what
keeps this safe if a later pybullet fixes it: then it adds none and nothing is
released).
"""

from __future__ import annotations

import ctypes
import sys
from collections.abc import Callable
from typing import Any

_py_decref = ctypes.pythonapi.Py_DecRef
_py_decref.argtypes = [ctypes.py_object]
_py_decref.restype = None

#: More extra references than this per list are not the known leak; nothing is released then.
MAX_LEAKED_PER_LIST = 4


#: The keyword arguments whose references leak (``rgbaColor`` and the like do not).
MESH_ARGUMENTS = ("vertices", "indices", "uvs", "normals")


def _lists_in(arguments: dict[str, Any]) -> list[list]:
    """The mesh list arguments and their directly nested lists (the per-vertex rows)."""
    outer = [arguments[name] for name in MESH_ARGUMENTS if isinstance(arguments.get(name), list)]
    return outer + [row for value in outer for row in value if isinstance(row, list)]


def _call_counting(
    function: Callable[..., Any], args: tuple, arguments: dict[str, Any]
) -> tuple[Any, list[list], int]:
    """Call ``function``; return its result, the mesh lists and the references it added to each
    (-1 if it added different numbers to different lists, or a list was passed twice)."""
    lists = _lists_in(arguments)
    before = list(map(sys.getrefcount, lists))
    result = function(*args, **arguments)
    added = {after - count for after, count in zip(map(sys.getrefcount, lists), before)}
    distinct = len({id(held) for held in lists}) == len(lists)  # a repeated row gains more
    return result, lists, (added.pop() if len(added) == 1 and distinct else -1)


def call_releasing_references(function: Callable[..., Any], *args: Any, **arguments: Any) -> Any:
    """Call a pybullet mesh function and release the references it leaks to its list arguments.

    Args:
        function: e.g. ``client.createVisualShape``.
        *args: passed through.
        **arguments: passed through; the lists among :data:`MESH_ARGUMENTS` (and their rows) are
            checked.

    Returns:
        Whatever ``function`` returns.
    """
    result, lists, leaked = _call_counting(function, args, arguments)
    if 0 < leaked <= MAX_LEAKED_PER_LIST:
        for held in lists:
            for _ in range(leaked):
                _py_decref(held)
    return result
