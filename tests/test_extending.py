"""docs/extending.md's recipes, run as written: each ``<!-- file: NAME -->`` block is written to a
scratch folder and the recipe's own test runs there (in a fresh interpreter, so that the
parts it registers stay out of this process's registries)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import lint_imports  # noqa: E402 - scripts/ is not a package

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "extending.md"
BLOCK = re.compile(r"<!-- file: (?P<name>[\w.]+) -->\n```python\n(?P<code>.*?)```", re.S)


def guide_files() -> dict[str, str]:
    return {m["name"]: m["code"] for m in BLOCK.finditer(GUIDE.read_text())}


def run_pytest(folder: Path, tests: list[str], pythonpath: list[Path]) -> None:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(str(p) for p in pythonpath)}
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "--rootdir",
        str(folder),
        *tests,
    ]
    result = subprocess.run(
        command, cwd=folder, env=env, capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]


def test_the_guide_has_the_four_recipes():
    assert set(guide_files()) == {
        "majority.py",
        "test_majority.py",
        "confusion.py",
        "test_confusion.py",
        "random_walk.py",
        "test_random_walk.py",
        "metric_row.py",
        "metric_value.py",
        "test_progress.py",
    }


def test_method_perception_and_policy_recipes_run(tmp_path):
    files = guide_files()
    for name in ("majority", "confusion", "random_walk"):
        (tmp_path / f"{name}.py").write_text(files[f"{name}.py"])
        (tmp_path / f"test_{name}.py").write_text(files[f"test_{name}.py"])
    run_pytest(
        tmp_path, ["test_majority.py", "test_confusion.py", "test_random_walk.py"], [tmp_path]
    )
    # ... and each is reachable from the command line through --plugin.
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "evaluate.py"),
            "--plugin",
            "random_walk.py",
            "--plugin",
            "majority.py",
            "--policy",
            "random_walk",
            "--perception",
            "noisy",
            "--methods",
            "majority",
            "--episodes",
            "1",
            "--max-steps",
            "15",
            "--no-progress",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert re.search(r"random_walk .* majority .* noisy", result.stdout), result.stdout
    tuned = tmp_path / "tuned.json"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "objnav_env.pipelines.tune_methods",
            "--plugin",
            "majority.py",
            "--perception",
            "noisy",
            "--methods",
            "majority",
            "--trials",
            "2",
            "--batch",
            "2",
            "--episodes",
            "1",
            "--max-steps",
            "15",
            "--out",
            str(tuned),
            "--storage",
            str(tmp_path / "t.db"),
            "--no-progress",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "min_votes" in json.loads(tuned.read_text())["rows"]["majority"]["params"]


def test_metric_recipe_runs_on_a_patched_copy_of_the_package(tmp_path):
    files = guide_files()
    package = lint_imports.stage(tmp_path / "site", link_data=True) / "objnav_env"
    staged = package.parent
    metrics = package / "core" / "metrics.py"
    text = metrics.read_text()
    row_anchor = re.search(r"\n    Metric\(\"soft_spl\".*?\),\n", text, re.S)
    value_anchor = '            "soft_spl": soft_success * efficiency,\n'
    assert row_anchor and value_anchor in text, (
        "the recipe's anchors moved: update docs/extending.md"
    )
    text = text[: row_anchor.end()] + files["metric_row.py"] + text[row_anchor.end() :]
    text = text.replace(value_anchor, value_anchor + files["metric_value.py"])
    metrics.write_text(text)
    (tmp_path / "test_progress.py").write_text(files["test_progress.py"])
    run_pytest(tmp_path, ["test_progress.py"], [staged])


@pytest.mark.parametrize("name", ["majority.py", "confusion.py", "random_walk.py"])
def test_recipe_files_keep_the_house_rules(name, tmp_path):
    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed")
    path = tmp_path / name
    path.write_text(guide_files()[name])
    result = subprocess.run(
        [ruff, "check", "--config", str(ROOT / "pyproject.toml"), str(path)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout
