"""Unpickling that runs no code a file brings: only named, data-only globals may appear.

A pickle is a program: ``GLOBAL os system`` then ``REDUCE`` runs a shell command. An SB3
checkpoint keeps its spaces, schedules and policy class as (cloud)pickles inside its ``data``
member, so loading one with ``PPO.load`` runs whatever its author put there.
:func:`restricted_loads` reads such a pickle with Python's own (pure-Python) unpickler, with
two gates:

* ``find_class`` resolves only the ``(module, name)`` pairs it is given, to the objects it is
  given (an allowlist, which also maps renamed modules to today's classes);
* ``REDUCE`` may call only the allowlisted *callables* (numpy's array and generator
  reconstructors, ``collections.deque``...); a class used as a value (a policy class) or
  rebuilt with ``NEWOBJ`` + ``BUILD`` (a space: ``cls.__new__`` and its ``__setstate__``, no
  ``__init__``) is never called with the file's arguments. The protocol-0/1 ``INST`` and ``OBJ``
  opcodes, which call classes, are refused, and so is ``BUILD`` on an allowlisted object
  itself (which would set attributes of a class).

Anything else raises :class:`~objnav_env.core.limits.UnsafeInputError` naming the file and the
global, before it is resolved, let alone called.
"""

from __future__ import annotations

import io
import pickle
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from objnav_env.core.limits import UnsafeInputError

#: The pure-Python unpickler (``pickle._Unpickler``): its opcodes are methods that can be
#: overridden, unlike the C one's.
_PythonUnpickler: type = vars(pickle)["_Unpickler"]


class _Restricted(_PythonUnpickler):
    """``pickle._Unpickler`` with an allowlist of globals and of callables (see the module)."""

    def __init__(
        self,
        data: bytes,
        allowed: Mapping[tuple[str, str], Any],
        callables: frozenset[int],
        source: str,
    ) -> None:
        super().__init__(io.BytesIO(data))
        self._allowed = allowed
        self._callables = callables
        self._named = frozenset(id(value) for value in allowed.values())
        self._source = source
        self.dispatch = dict(_PythonUnpickler.dispatch)
        self.dispatch[pickle.REDUCE[0]] = type(self).load_reduce
        self.dispatch[pickle.BUILD[0]] = type(self).load_build
        self.dispatch[pickle.INST[0]] = type(self).load_inst
        self.dispatch[pickle.OBJ[0]] = type(self).load_obj

    def find_class(self, module: str, name: str) -> Any:
        try:
            return self._allowed[(module, name)]
        except (KeyError, TypeError):
            raise UnsafeInputError(
                self._source,
                f"its pickle refers to {module}.{name}, which is not among the data-only types "
                "it may hold; nothing in it was run",
            ) from None

    def load_reduce(self) -> None:
        function = self.stack[-2]
        if id(function) not in self._callables:
            raise UnsafeInputError(
                self._source,
                f"its pickle calls {getattr(function, '__qualname__', type(function).__name__)}, "
                "which it may only name, not call; nothing in it was run",
            )
        _PythonUnpickler.load_reduce(self)

    def load_build(self) -> None:
        if id(self.stack[-2]) in self._named:  # an allowed class or function, not an instance
            raise UnsafeInputError(
                self._source,
                f"its pickle sets attributes of {getattr(self.stack[-2], '__qualname__', '?')} "
                "itself, which is refused; nothing in it was run",
            )
        _PythonUnpickler.load_build(self)

    def load_inst(self) -> None:
        raise UnsafeInputError(
            self._source, "its pickle uses the INST opcode (protocol 0), which is refused"
        )

    def load_obj(self) -> None:
        raise UnsafeInputError(
            self._source, "its pickle uses the OBJ opcode (protocol 1), which is refused"
        )


def restricted_loads(
    data: bytes,
    allowed: Mapping[tuple[str, str], Any],
    callables: tuple[Any, ...] = (),
    *,
    source: str | Path,
) -> Any:
    """Unpickle ``data`` with only ``allowed`` globals, calling only ``callables``.

    Args:
        data: the pickle.
        allowed: ``(module, name)`` -> the object it stands for.
        callables: the allowed objects that ``REDUCE`` may call (by identity).
        source: the file (and member) it came from, for messages.

    Raises:
        UnsafeInputError: the pickle names a global outside ``allowed`` or calls one outside
            ``callables``.
        pickle.UnpicklingError, EOFError, ValueError, TypeError: a corrupt pickle.
    """
    ids = frozenset(id(function) for function in callables)
    return _Restricted(data, allowed, ids, str(source)).load()
