"""The import contracts of pyproject.toml hold, and they can fail."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import lint_imports  # noqa: E402


def _lint(staged: Path) -> subprocess.CompletedProcess:
    return lint_imports.run(staged, capture=True)


def test_layers_are_kept():
    result = lint_imports.main(capture=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout and "KEPT" in result.stdout


def test_an_upward_import_inside_a_function_breaks_the_contract(tmp_path):
    staged = lint_imports.stage(tmp_path)
    registry = staged / "objnav_env" / "core" / "registry.py"
    registry.write_text(
        registry.read_text()
        + "\n\ndef _sneaky():\n    from objnav_env.pipelines import tune_methods\n"
    )
    result = _lint(staged)
    assert result.returncode != 0
    assert (
        "objnav_env.core.registry" in result.stdout
        and "objnav_env.pipelines.tune_methods" in result.stdout
    )


def test_a_cycle_inside_a_package_breaks_the_contract(tmp_path):
    staged = lint_imports.stage(tmp_path)
    grid = staged / "objnav_env" / "mapping" / "grid.py"
    grid.write_text(grid.read_text() + "\nfrom objnav_env.mapping import egomaps  # noqa\n")
    result = _lint(staged)
    assert result.returncode != 0
    assert "No cycles are allowed in objnav_env.mapping" in result.stdout
