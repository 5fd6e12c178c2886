"""Declarative validation of decoded JSON documents (machinery for scene files).

A record type (a JSON object) is a table of :class:`Field` rows
``(name, parser, default)``. A parser takes ``(value, where)`` -- the decoded JSON
value and its JSON path, e.g. ``objects[3].size`` -- and returns the Python value
or raises :class:`FieldError`. The public loaders turn a :class:`FieldError` into a
:class:`~objnav_env.scene.spec.SceneError` naming the file. The tables for the
scene schema are in :mod:`objnav_env.scene.io.schema`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from objnav_env.core.validation import did_you_mean

#: JSON path of the document itself.
ROOT = "$"

Parser = Callable[[Any, str], Any]


class FieldError(Exception):
    """A value in a document is wrong; ``field`` is its JSON path."""

    def __init__(self, message: str, field: str):
        super().__init__(message)
        self.message = message
        self.field = field


class NonFinite:
    """Stand-in for a ``NaN``/``Infinity`` token while decoding (rejected by parsers)."""

    def __init__(self, token: str):
        self.token = token

    def __repr__(self) -> str:
        return self.token


class JsonObject(dict):
    """A decoded JSON object that remembers keys it saw more than once."""

    def __init__(self, pairs: list[tuple[str, Any]]):
        super().__init__()
        self.duplicates: list[str] = []
        for key, value in pairs:
            if key in self and key not in self.duplicates:
                self.duplicates.append(key)
            self[key] = value


def join(where: str, key: str | int) -> str:
    """JSON path of a member (``str`` key) or element (``int`` index) of ``where``."""
    if isinstance(key, int):
        return f"{where}[{key}]"
    return key if where == ROOT else f"{where}.{key}"


def describe(value: Any) -> str:
    """Short description of a JSON value for error messages."""
    if isinstance(value, NonFinite):
        return value.token
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, numbers.Real):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"string {value!r}" if len(value) <= 40 else f"a string of {len(value)} characters"
    if isinstance(value, (list, tuple)):
        return f"an array of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


# --------------------------------------------------------------------------- scalars
def number(
    *, low: float | None = None, high: float | None = None, positive: bool = False
) -> Parser:
    """A finite JSON number (not a boolean) in ``[low, high]`` (``> 0`` if ``positive``)."""
    bounds = []
    if positive:
        bounds.append("> 0")
    if low is not None and high is not None:
        bounds.append(f"in [{low:g}, {high:g}]")
    elif low is not None:
        bounds.append(f">= {low:g}")
    elif high is not None:
        bounds.append(f"<= {high:g}")
    wanted = "a number" + (" " + " and ".join(bounds) if bounds else "")

    def parse(value: Any, where: str) -> float:
        if isinstance(value, NonFinite):
            raise FieldError(f"{value.token} is not allowed; expected {wanted}", where)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise FieldError(f"expected {wanted}, got {describe(value)}", where)
        result = float(value)
        if not math.isfinite(result):
            raise FieldError(f"expected a finite number, got {value!r}", where)
        if (
            (positive and result <= 0)
            or (low is not None and result < low)
            or (high is not None and result > high)
        ):
            raise FieldError(f"expected {wanted}, got {value!r}", where)
        return result

    return parse


def integer(*, low: int | None = None) -> Parser:
    """A JSON integer (``3``, not ``3.0`` and not a boolean), ``>= low``."""
    wanted = "an integer" + (f" >= {low}" if low is not None else "")

    def parse(value: Any, where: str) -> int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise FieldError(f"expected {wanted}, got {describe(value)}", where)
        if low is not None and value < low:
            raise FieldError(f"expected {wanted}, got {value}", where)
        return int(value)

    return parse


def string(*, nonempty: bool = True) -> Parser:
    """A JSON string (non-empty unless told otherwise)."""

    def parse(value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise FieldError(f"expected a string, got {describe(value)}", where)
        if nonempty and not value.strip():
            raise FieldError("expected a non-empty string", where)
        return value

    return parse


def choice(options: tuple[str, ...], what: str) -> Parser:
    """One of ``options``; unknown names get a suggestion and the full list."""

    def parse(value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise FieldError(f"expected a {what} name (string), got {describe(value)}", where)
        if value not in options:
            raise FieldError(
                f"unknown {what} {value!r}{did_you_mean(value, options)}; known: {', '.join(options)}",
                where,
            )
        return value

    return parse


def nullable(parser: Parser) -> Parser:
    """``null`` (→ None) or whatever ``parser`` accepts."""

    def parse(value: Any, where: str) -> Any:
        return None if value is None else parser(value, where)

    return parse


# --------------------------------------------------------------------------- containers
def vector(n: int, item: Parser, what: str = "numbers") -> Parser:
    """A JSON array of exactly ``n`` items, returned as a tuple."""

    def parse(value: Any, where: str) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            raise FieldError(f"expected an array of {n} {what}, got {describe(value)}", where)
        return tuple(item(element, join(where, i)) for i, element in enumerate(value))

    return parse


def array(item: Parser) -> Parser:
    """A JSON array of any length, returned as a tuple."""

    def parse(value: Any, where: str) -> tuple:
        if not isinstance(value, list):
            raise FieldError(f"expected an array, got {describe(value)}", where)
        return tuple(item(element, join(where, i)) for i, element in enumerate(value))

    return parse


def no_duplicate_keys(value: dict, where: str) -> None:
    """Refuse an object that had a key more than once (see :class:`JsonObject`)."""
    for key in getattr(value, "duplicates", ()):
        raise FieldError("key appears more than once in this object; keep one", join(where, key))


def json_object(value: Any, where: str) -> dict:
    """``value`` if it is a JSON object without repeated keys."""
    if not isinstance(value, dict):
        raise FieldError(f"expected an object, got {describe(value)}", where)
    no_duplicate_keys(value, where)
    return value


def mapping(key: Parser, value: Parser) -> Parser:
    """A JSON object with free keys (each checked by ``key``), returned as a dict."""

    def parse(data: Any, where: str) -> dict:
        json_object(data, where)
        return {
            key(name, join(where, name)): value(item, join(where, name))
            for name, item in data.items()
        }

    return parse


_REQUIRED = object()


@dataclass(frozen=True)
class Field:
    """One member of a record: JSON name, parser and default (absent → required)."""

    name: str
    parse: Parser
    default: Any = _REQUIRED


def dataclass_default(cls: type, name: str) -> Any:
    """The default of dataclass field ``name`` of ``cls`` (raises if it has none)."""
    for member in dataclasses.fields(cls):
        if member.name == name:
            if member.default is not dataclasses.MISSING:
                return member.default
            if member.default_factory is not dataclasses.MISSING:
                return member.default_factory()
    raise KeyError(f"{cls.__name__}.{name} has no default")


Check = Callable[[dict[str, Any], str], None]


def record(
    fields: tuple[Field, ...], build: Callable[..., Any] | None = None, check: Check | None = None
) -> Parser:
    """A JSON object with exactly the members in ``fields``.

    Rejects non-objects, duplicate keys, unknown keys (with a suggestion) and
    missing required keys; parses each member; runs ``check(values, where)`` for
    cross-field rules; returns ``build(**values)`` (or the dict of values).
    """
    names = tuple(f.name for f in fields)

    def parse(value: Any, where: str) -> Any:
        if not isinstance(value, dict):
            raise FieldError(
                f"expected an object with fields {', '.join(names)}; got {describe(value)}", where
            )
        no_duplicate_keys(value, where)
        for key in value:
            if key not in names:
                raise FieldError(
                    f"unknown field {key!r}{did_you_mean(key, names)}; known fields: {', '.join(names)}",
                    join(where, key),
                )
        values: dict[str, Any] = {}
        for f in fields:
            if f.name in value:
                values[f.name] = f.parse(value[f.name], join(where, f.name))
            elif f.default is _REQUIRED:
                raise FieldError(f"missing required field {f.name!r}", join(where, f.name))
            else:
                values[f.name] = f.default
        if check is not None:
            check(values, where)
        return values if build is None else build(**values)

    return parse


def optional_field(cls: type, name: str, parser: Parser) -> Field:
    """A field that may be omitted, defaulting to the dataclass default."""
    return Field(name, parser, dataclass_default(cls, name))


def header(fmt: str, versions: tuple[int, ...]) -> tuple[Field, ...]:
    """The ``format`` and ``version`` fields every document starts with."""
    return (Field("format", choice((fmt,), "format")), Field("version", choice_int(versions)))


def choice_int(versions: tuple[int, ...]) -> Parser:
    """A version number among ``versions``."""
    plain = integer()

    def parse(value: Any, where: str) -> int:
        version = plain(value, where)
        if version not in versions:
            raise FieldError(
                f"unsupported version {version}; this objnav_env reads version(s) {', '.join(map(str, versions))}",
                where,
            )
        return version

    return parse


def check_header(data: Any, fmt: str, versions: tuple[int, ...]) -> None:
    """Check the top level is an object of format ``fmt`` and a supported version.

    Runs before the full record so that a file of another format or a newer
    version is reported as such rather than as a list of unknown fields.
    """
    if not isinstance(data, dict):
        raise FieldError(f"expected a JSON object at the top level, got {describe(data)}", ROOT)
    for f in header(fmt, versions):
        if f.name not in data:
            raise FieldError(
                f"missing required field {f.name!r} (a {fmt} document starts with "
                f'"format": "{fmt}", "version": {versions[-1]})',
                f.name,
            )
        f.parse(data[f.name], f.name)
