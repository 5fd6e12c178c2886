"""The repository stands alone: no code reads, and no page links, a path outside it."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Files whose text could point outside the repository.
TEXT_SUFFIXES = {".py", ".md", ".yml", ".yaml", ".toml", ".sh", ".cfg", ".ini", ".txt"}
TEXT_NAMES = {"Makefile"}
#: Folders that are outputs, environments or caches, not the project.
SKIPPED_DIRS = {"build", "site", "runs", "results", "data", "__pycache__", "node_modules"}
#: A relative path that climbs out of the repository root, or a machine's absolute path.
OUTSIDE = re.compile(r"\.\./shared\b|(?<![\w.])shared/(?:paper|DESIGN)|/work/")
PARENTS = re.compile(r"Path\(__file__\)(?:\.resolve\(\))?\.parents\[(\d+)\]")


def _skipped(folder: str) -> bool:
    return folder.startswith(".") or folder in SKIPPED_DIRS or folder.endswith(".egg-info")


def _project_files() -> list[Path]:
    files = []
    for folder, dirs, names in os.walk(ROOT):
        dirs[:] = [d for d in dirs if not _skipped(d)]
        text_files = [n for n in names if Path(n).suffix in TEXT_SUFFIXES or n in TEXT_NAMES]
        files += [Path(folder) / n for n in text_files]
    return sorted(files)


FILES = _project_files()


def test_the_walk_sees_the_project():
    names = {str(path.relative_to(ROOT)) for path in FILES}
    expected = {"README.md", "Makefile", "scripts/compare_with_paper.py", "docs/design.md"}
    assert expected <= names


def test_no_file_points_outside_the_repository():
    problems = []
    for path in FILES:
        if path == Path(__file__).resolve():
            continue  # this file names the patterns it looks for
        text = path.read_text(errors="replace")
        name = path.relative_to(ROOT)
        for match in OUTSIDE.finditer(text):
            problems.append(f"{name}:{text.count(chr(10), 0, match.start()) + 1}: {match.group(0)}")
        if path.suffix == ".py":
            # Path(__file__).parents[k] is above the repository root once k exceeds the depth.
            depth = len(path.relative_to(ROOT).parts) - 1
            above = [m.group(0) for m in PARENTS.finditer(text) if int(m.group(1)) > depth]
            problems += [f"{name}: {expression}" for expression in above]
    listing = "\n".join(problems)
    assert not problems, f"paths outside the repository (users get only the repository):\n{listing}"
