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
