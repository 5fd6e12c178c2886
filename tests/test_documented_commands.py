"""Every command that README.md, docs/*.md and the Makefile quote works as quoted.

The commands are read from the documents themselves (``tests/documented_commands.py``), so a
new command in the docs is checked without anyone listing it here:

- each Python program (``python -m module``, ``python script.py``) prints its usage on
  ``--help`` and exits 0; the default run does this for all of them in forked children of
  one process (the shared imports are paid once), and the slow run does it in one fresh
  interpreter per program;
- each ``make`` target exists and each quoted shell script parses;
- the commands the docs name as removed (CHANGELOG.md's renamed table) are gone;
- a handful run for real on a tiny size, writing into ``tmp_path``; more of them are behind
  the ``slow`` marker (``pytest -m slow tests/test_documented_commands.py``).

A command that needs an optional dependency that is not installed is skipped, naming it and
the extra that installs it.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from documented_commands import (
    ROOT,
    documented_commands,
    make_targets,
    markdown_commands,
    programs,
    removed_programs,
)

#: Optional dependencies (top-level module → the extra of pyproject.toml that installs it).
OPTIONAL = {
    "ray": "ray",
    "rl_zoo3": "integrations",
    "torchrl": "integrations",
    "tianshou": "integrations",
    "miniworld": "peer",
    "mkdocs": "test",
    "pytest": "test",
    "pygame": "test",
    "moviepy": "test",
}
#: Seconds a command may take (``--help`` or a tiny run) before it counts as hung.
TIMEOUT = 300

PROGRAMS = programs()
PYTHON_PROGRAMS = sorted(p for p in PROGRAMS if p[0] != "make" and not p[0].endswith(".sh"))
MAKE_PROGRAMS = sorted(p for p in PROGRAMS if p[0] == "make")
SHELL_SCRIPTS = sorted(p for p in PROGRAMS if p[0].endswith(".sh"))


def _program_id(program: tuple[str, ...]) -> str:
    return " ".join(program)


def _missing_optional(output: str) -> str | None:
    """The optional dependency a failed command lacks, if that is why it failed."""
    for name in re.findall(r"No module named '([\w.]+)'", output):
        top = name.split(".")[0]
        if top in OPTIONAL and importlib.util.find_spec(top) is None:
            return f"needs {top!r}, not installed (pip install -e '.[{OPTIONAL[top]}]')"
    return None


def _where(program: tuple[str, ...]) -> str:
    quoted = PROGRAMS[program][0]
    return f"quoted in {quoted.source}:{quoted.line} as `{quoted.text}`"


def _check_help(program: tuple[str, ...], returncode: int, output: str) -> None:
    if returncode != 0 and (reason := _missing_optional(output)):
        pytest.skip(f"{_program_id(program)} {reason}")
    command = f"`python {_program_id(program)} --help`"
    tail = output[-3000:]
    assert returncode == 0, f"{command} exited {returncode} ({_where(program)}):\n{tail}"
    assert "usage" in output.lower(), f"{command} printed no usage ({_where(program)}):\n{tail}"


def run(*argv: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """Run ``python *argv`` with this interpreter in a fresh process."""
    return subprocess.run(
        [sys.executable, *argv],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )


def run_ok(*argv: str, cwd: Path = ROOT) -> str:
    """Run ``python *argv`` in ``cwd``; fail with its output unless it exits 0; returns stdout.

    The tiny runs that write run in their ``tmp_path``, so that whatever a command writes by
    default (under ``results/``, say) stays out of the repository.
    """
    done = run(*argv, cwd=cwd)
    if done.returncode != 0 and (reason := _missing_optional(done.stderr)):
        pytest.skip(f"{argv[0]} {reason}")
    output = f"{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    assert done.returncode == 0, f"`python {' '.join(argv)}` exited {done.returncode}:\n{output}"
    return done.stdout


# --- The extractor ---------------------------------------------------------------------------


def test_the_extractor_reads_blocks_spans_continuations_and_comments(tmp_path, monkeypatch):
    page = tmp_path / "page.md"
    page.write_text(
        "Run `python -m pkg.inline --flag` or `make it`; not `python_thing`.\n\n"
        "```bash\n"
        "# a comment line\n"
        "python tool.py --a 1 \\\n"
        "    --b 2   # trailing comment\n"
        "mkdir -p out && N=3 python -m pkg.chained --x\n"
        "PY=.venv/bin/python bash scripts/job.sh\n"
        "```\n\n"
        "```python\n"
        "python_code = 'python -m not.a.command'\n"
        "```\n"
    )
    monkeypatch.setattr("documented_commands.ROOT", tmp_path)
    found = [(c.text, c.program, c.line) for c in markdown_commands(page)]
    assert ("python tool.py --a 1 --b 2", ("tool.py",), 5) in found
    assert ("python -m pkg.chained --x", ("-m", "pkg.chained"), 7) in found
    assert ("bash scripts/job.sh", ("scripts/job.sh",), 8) in found
    assert ("python -m pkg.inline --flag", ("-m", "pkg.inline"), 1) in found
    assert ("make it", ("make", "it"), 1) in found
    assert len(found) == 5, found


def test_the_documents_quote_the_known_commands():
    assert len(documented_commands()) > 100
    known = [
        ("evaluate.py",),
        ("train.py",),
        ("-m", "objnav_env.pipelines.ppo_card"),
        ("make", "tables"),
        ("scripts/compare_with_paper.py",),
        ("scripts/lint_imports.py",),
        ("tests/bad_inputs.py",),
    ]
    for program in known:
        assert program in PROGRAMS, f"the extractor no longer finds {program}"
    assert ("-m", "objnav_env.scene.build") in removed_programs()
    assert ("-m", "objnav_env.training.ppo") not in PROGRAMS, "a module, not a command"


# --- Every program ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def help_results() -> dict[tuple[str, ...], dict]:
    """``--help`` of every documented Python program, each in a forked child of one process."""
    argvs = [[*program, "--help"] for program in PYTHON_PROGRAMS]
    done = subprocess.run(
        [sys.executable, "tests/documented_commands.py", "--run-forked"],
        input=json.dumps(argvs),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=TIMEOUT * 2,
        check=False,
    )
    assert done.returncode == 0, f"the forked runner failed:\n{done.stderr[-3000:]}"
    return {tuple(result["argv"][:-1]): result for result in json.loads(done.stdout)}


@pytest.mark.parametrize("program", PYTHON_PROGRAMS, ids=_program_id)
def test_documented_program_prints_its_usage(program, help_results):
    result = help_results[program]
    _check_help(program, result["returncode"], result["output"])


@pytest.mark.slow
@pytest.mark.parametrize("program", PYTHON_PROGRAMS, ids=_program_id)
def test_documented_program_prints_its_usage_in_a_fresh_interpreter(program):
    done = run(*program, "--help")
    _check_help(program, done.returncode, done.stdout + done.stderr)


@pytest.mark.parametrize("program", MAKE_PROGRAMS, ids=_program_id)
def test_documented_make_target_exists(program):
    targets = make_targets(ROOT / "Makefile")
    assert program[1] in targets, f"`make {program[1]}` ({_where(program)}): no such target"


@pytest.mark.parametrize("program", SHELL_SCRIPTS, ids=_program_id)
def test_documented_shell_script_parses(program):
    script = ROOT / program[0]
    assert script.is_file(), f"{program[0]} ({_where(program)}) does not exist"
    done = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("program", sorted(removed_programs()), ids=_program_id)
def test_commands_the_docs_call_removed_are_gone(program):
    assert program[0] == "-m", program
    path = ROOT / program[1].replace(".", "/")
    assert not path.with_suffix(".py").exists() and not (path / "__init__.py").exists(), (
        f"{program[1]} exists, but CHANGELOG.md lists it as renamed"
    )


def test_pipelines_hold_only_command_line_entry_points():
    import ast

    for path in sorted((ROOT / "objnav_env" / "pipelines").glob("*.py")):
        if path.stem.startswith("_"):
            continue
        tree = ast.parse(path.read_text())
        assert any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body), (
            f"objnav_env/pipelines/{path.name} has no main(): library code belongs in the layer that owns it"
        )


# --- Tiny real runs ----------------------------------------------------------------------------


def test_compare_with_paper_reads_the_shipped_paper_tables():
    printed = run_ok("scripts/compare_with_paper.py", "docs/results/shortest_path_seg_rgbd.json")
    (line,) = [x for x in printed.splitlines() if x.startswith("| `weighted_averaging` |")]
    paper_emsanet_row = "| 74.9 | 8.7 | 16.4 | 4.58 | 0.08 |"
    assert line.rstrip().endswith(paper_emsanet_row), line


def test_rl_table_md_prints_the_papers_ppo_row():
    printed = run_ok("scripts/rl_table_md.py", "docs/results/rl/ppo_gt_seg_rgbd.json")
    assert "75.0 / 3.8 / 21.2 (emsanet)" in printed  # the paper's PPO ground-truth row


def test_the_pipelines_list_names_every_command_and_no_library_module():
    printed = run_ok("-m", "objnav_env.pipelines")
    listed = {line.split()[0] for line in printed.splitlines()[1:] if line.strip()}
    assert {"calibrate_perception", "tune_methods", "ppo_card", "train_found"} <= listed
    assert not listed & {"_outputs", "__main__"}
    # evaluate and train are quoted as their top-level wrappers, evaluate.py and train.py.
    undocumented = sorted(
        n
        for n in listed
        if ("-m", f"objnav_env.pipelines.{n}") not in PROGRAMS and (f"{n}.py",) not in PROGRAMS
    )
    assert not undocumented, f"offline commands no page quotes: {undocumented}"


def test_evaluate_runs_one_episode(tmp_path):
    out = tmp_path / "expert.json"
    run_ok(
        str(ROOT / "evaluate.py"),
        "--policy",
        "shortest_path",
        "--perception",
        "gt",
        "--split",
        "val",
        "--episodes",
        "1",
        "--out",
        str(out),
        "--no-progress",
        cwd=tmp_path,
    )
    (row,) = json.loads(out.read_text())["rows"]
    assert row["episodes"] == 1 and row["SR"] == 100.0


def test_ppo_card_writes_into_the_run_folder_by_default(tmp_path):
    from objnav_env.agents.ppo.policy import CHECKPOINT_DIR

    run_folder = tmp_path / "run"
    run_folder.mkdir()
    shutil.copy(CHECKPOINT_DIR / "ppo_gt.zip", run_folder / "best.zip")
    shutil.copy(CHECKPOINT_DIR / "ppo_gt.json", run_folder / "settings.json")
    shipped = {path.name: path.stat().st_mtime_ns for path in CHECKPOINT_DIR.iterdir()}
    run_ok(
        "-m",
        "objnav_env.pipelines.ppo_card",
        str(run_folder),
        "--name",
        "demo",
        "--history",
        str(CHECKPOINT_DIR / "ppo_gt.history.json"),
        cwd=tmp_path,
    )
    card = run_folder / "card"
    assert (card / "demo.zip").is_file() and "## Recipe" in (card / "demo.md").read_text()
    assert {path.name: path.stat().st_mtime_ns for path in CHECKPOINT_DIR.iterdir()} == shipped


@pytest.mark.slow
def test_evaluation_plots_and_failures_run_on_the_shipped_results(tmp_path):
    tables = (ROOT / "docs/results").glob("shortest_path_*.json")
    results = sorted(str(p.relative_to(ROOT)) for p in tables)
    run_ok("-m", "objnav_env.evaluation.plots", *results, "--out", str(tmp_path / "gap.png"))
    assert (tmp_path / "gap.png").stat().st_size > 10_000
    rl_files = (ROOT / "docs/results/rl").glob("*_seg_rgbd.json")
    rl = sorted(str(p.relative_to(ROOT)) for p in rl_files)
    assert run_ok("-m", "objnav_env.pipelines.failures", *rl, "--candidate-log").strip()
    assert "| row |" in run_ok("-m", "objnav_env.pipelines.failures", *results)


@pytest.mark.slow
def test_tune_methods_and_fit_stubborn_tiny(tmp_path):
    tuned = tmp_path / "noisy.json"
    run_ok(
        "-m",
        "objnav_env.pipelines.tune_methods",
        "--perception",
        "noisy",
        "--methods",
        "latest_filtered",
        "--trials",
        "2",
        "--batch",
        "2",
        "--episodes",
        "1",
        "--max-steps",
        "30",
        "--out",
        str(tuned),
        "--no-progress",
        cwd=tmp_path,
    )
    assert "latest_filtered" in json.loads(tuned.read_text())["rows"]
    classifier = tmp_path / "stubborn_noisy.json"
    run_ok(
        "-m",
        "objnav_env.pipelines.fit_stubborn",
        "--perception",
        "noisy",
        "--episodes",
        "1",
        "--out",
        str(classifier),
        "--no-progress",
        cwd=tmp_path,
    )
    assert json.loads(classifier.read_text())["episodes"] == 1


@pytest.mark.slow
def test_imitation_then_ppo_tiny(tmp_path):
    data, warm = tmp_path / "bc.npz", tmp_path / "run" / "bc0.zip"
    imitation = ("-m", "objnav_env.pipelines.ppo_imitation")
    run_ok(
        *imitation,
        "collect",
        "--episodes",
        "0:1",
        "--max-steps",
        "20",
        "--out",
        str(data),
        "--no-progress",
        cwd=tmp_path,
    )
    run_ok(
        *imitation,
        "pretrain",
        "--data",
        str(data),
        "--out",
        str(warm),
        "--epochs",
        "1",
        "--no-progress",
        cwd=tmp_path,
    )
    run_ok(
        str(ROOT / "train.py"),
        "--out",
        str(tmp_path / "run"),
        "--init",
        str(warm),
        "--total-steps",
        "32",
        "--n-steps",
        "32",
        "--batch-size",
        "32",
        "--n-envs",
        "1",
        "--no-eval",
        "--no-progress",
        cwd=tmp_path,
    )
    assert (tmp_path / "run" / "latest.zip").is_file()


@pytest.mark.slow
def test_dataset_recipe_tiny(tmp_path):
    dataset = tmp_path / "dataset"
    sizes = [
        f"--{split}-{what}={count}"
        for split in ("train", "val", "test")
        for what, count in (("scenes", 1), ("episodes", 2))
    ]
    run_ok(
        "-m",
        "objnav_env.pipelines.build_dataset",
        "--out",
        str(dataset),
        "--workers",
        "1",
        *sizes,
        cwd=tmp_path,
    )
    run_ok("-m", "objnav_env.pipelines.verify_dataset", "--dataset-dir", str(dataset), cwd=tmp_path)
    run_ok(
        "-m",
        "objnav_env.pipelines.draw_apartment",
        "--seed",
        "3",
        "--out",
        str(tmp_path / "apt.png"),
        cwd=tmp_path,
    )
    assert (tmp_path / "apt.png").stat().st_size > 1000


@pytest.mark.slow
def test_perception_recipe_tiny_leaves_the_shipped_weights_alone(tmp_path):
    from objnav_env.perception.learned import WEIGHTS_DIR

    shipped = {path.name: path.stat().st_mtime_ns for path in WEIGHTS_DIR.iterdir()}
    frames, weights = tmp_path / "frames", tmp_path / "weights"
    counts = [
        f"--{name}-{kind}={count}"
        for name in ("train", "calib", "test")
        for kind, count in (("episodes", 0), ("random", 4))
    ]
    run_ok(
        "-m",
        "objnav_env.pipelines.render_frames",
        "--out",
        str(frames),
        "--width",
        "128",
        "--height",
        "96",
        "--shift",
        "0",
        *counts,
        cwd=tmp_path,
    )
    run_ok(
        "-m",
        "objnav_env.pipelines.train_perception",
        "--model",
        "seg_rgbd",
        "--frames",
        str(frames),
        "--epochs",
        "1",
        "--batch-size",
        "4",
        "--threads",
        "1",
        "--out",
        str(weights),
        cwd=tmp_path,
    )
    run_ok(
        "-m",
        "objnav_env.pipelines.calibrate_perception",
        "--model",
        "seg_rgbd",
        "--frames",
        str(frames),
        "--weights",
        str(weights),
        "--out",
        str(weights),
        "--report",
        str(tmp_path / "calibration.json"),
        cwd=tmp_path,
    )
    assert (weights / "seg_rgbd.calibration.json").is_file() and (weights / "seg_rgbd.md").is_file()
    assert {path.name: path.stat().st_mtime_ns for path in WEIGHTS_DIR.iterdir()} == shipped
