"""Small checks shared by every layer's error messages."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(word: object, options: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the option closest to ``word``, or ``""``.

    Non-string words (a typo'd type rather than a typo'd name) get no suggestion.
    """
    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class UnknownOptionError(TypeError, ValueError):
    """An unknown keyword argument: both a ``TypeError`` (what Python raises for one, and what
    wrappers such as torchrl's ``GymEnv`` catch to drop arguments the env does not take) and
    a ``ValueError`` (what the rest of the library raises for bad input)."""


def unknown_option(owner: str, key: object, known: Iterable[str]) -> UnknownOptionError:
    """The error for ``owner(..., key=...)`` when ``key`` is not one of ``known``, worded as
    Python words it (``... got an unexpected keyword argument 'x'``) plus a suggestion."""
    known = list(known)
    return UnknownOptionError(
        f"{owner}() got an unexpected keyword argument {key!r}{did_you_mean(key, known)}; known: {', '.join(known)}"
    )
