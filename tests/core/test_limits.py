"""The caps on shared files: their overrides, the bounded reader and the table the docs show."""

from __future__ import annotations

import gzip
from pathlib import Path

import pytest

from objnav_env.core.limits import (
    JSON_MB,
    LIMITS,
    Limit,
    UnsafeInputError,
    contained,
    read_bounded,
)

ROOT = Path(__file__).resolve().parents[2]


def limits_table() -> str:
    """The markdown table of :data:`LIMITS` (docs/reliability.md holds a copy)."""
    rows = ["| Cap | Default | Override (environment variable) |", "|---|---:|---|"]
    for limit in LIMITS.values():
        default = f"{limit.default:,} MiB" if limit.unit == "MiB" else f"{limit.default:,}"
        rows.append(f"| {limit.what[0].upper()}{limit.what[1:]} | {default} | `{limit.env_var}` |")
    return "\n".join(rows)


def test_the_docs_list_every_cap_with_its_default_and_override():
    assert limits_table() in (ROOT / "docs" / "reliability.md").read_text(), limits_table()


def test_an_override_applies_and_a_bad_one_is_named(monkeypatch):
    limit = Limit("OBJNAV_TEST_LIMIT_MB", 3, "MiB", "a test")
    assert limit.value == 3 and limit.bytes == 3 << 20
    monkeypatch.setenv(limit.env_var, "5")
    assert limit.bytes == 5 << 20
    for bad in ("0", "-1", "1.5", "many"):
        monkeypatch.setenv(limit.env_var, bad)
        with pytest.raises(
            ValueError, match=f"OBJNAV_TEST_LIMIT_MB must be a positive integer .*{bad!r}"
        ):
            limit.value  # noqa: B018


def test_read_bounded_stops_at_the_cap_exactly(tmp_path, monkeypatch):
    monkeypatch.setenv(JSON_MB.env_var, "1")
    exact = tmp_path / "exact.gz"
    exact.write_bytes(gzip.compress(bytes(1 << 20)))
    assert len(read_bounded(exact)) == 1 << 20  # at the cap: read
    over = tmp_path / "over.gz"
    over.write_bytes(gzip.compress(bytes((1 << 20) + 1)))
    with pytest.raises(UnsafeInputError, match="decompresses to more than 1 MiB"):
        read_bounded(over)
    plain = tmp_path / "plain.json"
    plain.write_bytes(b" " * ((1 << 20) + 1))
    with pytest.raises(UnsafeInputError, match="is larger than 1 MiB"):
        read_bounded(plain)


def test_contained_follows_symlinks(tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    (root / "a.obj").write_text("")
    (root / "out").symlink_to(tmp_path)
    assert contained("a.obj", root, source="m.json") == (root / "a.obj").resolve()
    for escape in ("../x", "out/x", str(tmp_path / "x"), "/"):
        with pytest.raises(UnsafeInputError, match="m.json: .* outside the document's folder"):
            contained(escape, root, source="m.json")
