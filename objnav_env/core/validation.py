"""Small checks shared by every layer's error messages."""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from numbers import Integral, Real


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


# The one set of option checks every config uses. Each names the option, what it expects and
# what it got, and tests the type before the value, so a string or None never reaches numpy.


def _is_number(value: object) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def check_number(label: str, value: object, low: float, high: float, unit: str = "") -> None:
    """Refuse anything but a finite real number in ``[low, high]``.

    Args:
        label: the option as the user knows it, e.g. ``"cell_size"`` or ``"NoiseConfig.confusion"``.
        value: what was given.
        low, high: the closed range.
        unit: the unit's symbol for the message (``"m"``), if any.

    Raises:
        ValueError: ``"<label> must be a number (of <unit>) in [low, high], got <value>"`` for a
            non-number, ``"<label> must be in [low, high] <unit>, got <value>"`` for one out of range
            (NaN and infinities included).
    """
    units = {"m": "metres", "s": "seconds", "deg": "degrees", "px": "pixels"}
    if not _is_number(value):
        kind = f"a number of {units.get(unit, unit)}" if unit else "a number"
        raise ValueError(f"{label} must be {kind} in [{low}, {high}], got {value!r}")
    if not (math.isfinite(float(value)) and low <= float(value) <= high):  # type: ignore[arg-type]
        raise ValueError(
            f"{label} must be in [{low}, {high}]{' ' + unit if unit else ''}, got {value!r}"
        )


def check_int(label: str, value: object, low: int, high: int | None = None) -> None:
    """Refuse anything but an integer (not a bool) in ``[low, high]`` (no upper bound if None).

    Raises:
        ValueError: ``"<label> must be an int >= low"`` / ``"... an int in [low, high], got <value>"``.
    """
    wanted = f"an int in [{low}, {high}]" if high is not None else f"an int >= {low}"
    if (
        isinstance(value, bool)
        or not isinstance(value, Integral)
        or value < low
        or (high is not None and value > high)
    ):
        raise ValueError(f"{label} must be {wanted}, got {value!r}")


def check_flag(label: str, value: object) -> None:
    """Refuse anything but ``True`` or ``False`` (``1``, ``"yes"`` included).

    Raises:
        ValueError: ``"<label> must be True or False, got <value>"``.
    """
    if not isinstance(value, bool):
        raise ValueError(f"{label} must be True or False, got {value!r}")


def check_choice(label: str, value: object, allowed: Iterable[str]) -> None:
    """Refuse anything but one of ``allowed``.

    Raises:
        ValueError: ``"unknown <label> <value>(did you mean ...); known: a, b"``.
    """
    allowed = list(allowed)
    if value not in allowed:
        raise ValueError(
            f"unknown {label} {value!r}{did_you_mean(value, allowed)}; known: {', '.join(allowed)}"
        )
