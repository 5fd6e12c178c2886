"""The docs site builds without a warning, every page is in its nav, the README stays a
landing page that links every page, and the repo paths the README and the pages name exist."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
PAGES = sorted(DOCS.glob("*.md"))
README_MAX_LINES = 200

# What counts as a file path inside a code span: a known suffix, path characters only.
SUFFIXES = (".py", ".json", ".csv", ".md", ".sh", ".yml", ".yaml", ".png", ".zip", ".toml")
PATH_CHARS = re.compile(r"^[\w.\-/]+$")
# Patterns and placeholders (`tuned/<perception>.json`, `docs/results/rl/*.json`) name no one file.
WILDCARDS = ("*", "{", "<")
# Folders the commands write into (git-ignored), and the user's own places.
OUTPUT_PREFIXES = ("runs/", "data/", "results/", "/tmp", "~")
# Paths the text names that are not in this repository, each with the reason.
NOT_IN_REPO = {
    "sem_objnav/obj_nav/env.py": "the paper's released code, another repository",
    "sem_objnav/obj_nav/mapper.py": "the paper's released code, another repository",
    "sem_objnav/train_stubborn_nb_models.py": "the paper's released code, another repository",
    "checkpoints/step_N.zip": "train.py writes it under --out",
    "latest.zip": "train.py writes it under --out",
    "best.zip": "train.py writes it under --out",
    "curve.json": "train.py writes it under --out",
    "curve.png": "train.py writes it under --out",
    "settings.json": "train.py writes it under --out",
    "latest.state.json": "train.py writes it under --out",
}
# Folders the search for a bare file name skips (outputs, environments, caches).
SKIPPED_DIRS = {"build", "site", "runs", "results", "data", "__pycache__", "node_modules"}


def _code_spans(text: str) -> list[str]:
    """The inline code spans of a Markdown text (fenced blocks are commands, not references)."""
    prose = re.sub(r"^```.*?^```", "", text, flags=re.MULTILINE | re.DOTALL)
    return re.findall(r"`([^`]+)`", prose)


def _repo_file_names() -> set[str]:
    names: set[str] = set()
    for _folder, dirs, files in os.walk(ROOT):
        dirs[:] = [
            d
            for d in dirs
            if not d.startswith(".") and d not in SKIPPED_DIRS and not d.endswith(".egg-info")
        ]
        names.update(files)
    return names


def _named_paths(text: str) -> list[str]:
    paths = []
    for span in _code_spans(text):
        for token in re.split(r"[\s=]+", span):
            token = token.strip("()[],;:'\"")
            if not token.endswith(SUFFIXES) or any(c in token for c in WILDCARDS):
                continue
            if (
                not PATH_CHARS.match(token)
                or token.startswith(OUTPUT_PREFIXES)
                or token in NOT_IN_REPO
            ):
                continue
            paths.append(token)
    return paths


def test_mkdocs_build_is_strict_clean(tmp_path):
    pytest.importorskip("mkdocs")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stdout}\n{done.stderr}"


def test_readme_is_a_landing_page():
    lines = len(README.read_text().splitlines())
    assert lines <= README_MAX_LINES, (
        f"README.md has {lines} lines (at most {README_MAX_LINES}); move details to docs/"
    )


def test_readme_links_every_page():
    readme = README.read_text()
    missing = [page.name for page in PAGES if f"](docs/{page.name})" not in readme]
    assert not missing, f"README.md's Documentation list does not link {missing}"


@pytest.mark.parametrize("document", [README, *PAGES], ids=lambda path: str(path.relative_to(ROOT)))
def test_named_repo_paths_exist(document):
    """A path with a folder is relative to the repo root; a bare name is a top-level file or
    names a file somewhere in the repo (`ppo_gt.md` beside its checkpoint, `episodes.json`)."""
    names = None
    missing = []
    text = document.read_text()
    written_by_the_page = set(re.findall(r"<!-- file: ([\w.]+) -->", text))  # docs/extending.md
    for path in _named_paths(text):
        if path in written_by_the_page:
            continue
        if "/" in path:
            if not (ROOT / path).exists():
                missing.append(path)
            continue
        if (ROOT / path).is_file():
            continue
        names = _repo_file_names() if names is None else names
        if path not in names:
            missing.append(path)
    assert not missing, (
        f"{document.relative_to(ROOT)} names files that are not in the repo: {sorted(set(missing))}"
    )


def _nav_pages(entry) -> list[str]:
    if isinstance(entry, str):
        return [entry]
    if isinstance(entry, dict):
        return [page for value in entry.values() for page in _nav_pages(value)]
    if isinstance(entry, list):
        return [page for item in entry for page in _nav_pages(item)]
    return []


def test_every_page_is_in_the_nav():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = _nav_pages(config["nav"])
    missing = [page.name for page in PAGES if page.name not in nav]
    assert not missing, f"docs pages missing from mkdocs.yml's nav: {missing}"
    absent = [page for page in nav if page.endswith(".md") and not (DOCS / page).is_file()]
    assert not absent, f"mkdocs.yml's nav lists pages that do not exist: {absent}"
