"""The repository carries what a user needs and nothing twice: no tracked file over 5 MB, none
that ``.gitignore`` ignores (force-added), and one copy of each artefact."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The largest file the tree may carry, bytes.
MAX_BYTES = 5 * 1024 * 1024
#: Files at least this large count as artefacts that must not be committed twice, bytes.
ARTEFACT_BYTES = 100_000


def _git(*arguments: str) -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs a git checkout")
    done = subprocess.run(["git", *arguments], cwd=ROOT, capture_output=True, text=True, check=True)
    return [line for line in done.stdout.split("\0") if line]


def test_no_tracked_file_is_too_large_or_ignored():
    tracked = [ROOT / p for p in _git("ls-files", "-z") if (ROOT / p).is_file()]
    large = [
        f"{p.relative_to(ROOT)} ({p.stat().st_size / 1e6:.1f} MB)"
        for p in tracked
        if p.stat().st_size > MAX_BYTES
    ]
    assert not large, f"tracked files over 5 MB: {large}"
    ignored = _git("ls-files", "-z", "--cached", "--ignored", "--exclude-standard")
    assert not ignored, f"tracked files that .gitignore ignores (force-added): {ignored}"


def test_each_artefact_is_committed_once():
    copies: dict[str, list[str]] = {}
    for name in _git("ls-files", "-z"):
        path = ROOT / name
        if path.is_file() and path.stat().st_size >= ARTEFACT_BYTES:
            copies.setdefault(hashlib.sha256(path.read_bytes()).hexdigest(), []).append(name)
    twice = [names for names in copies.values() if len(names) > 1]
    assert not twice, f"byte-identical artefacts: {twice}"
