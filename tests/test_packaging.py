"""Packaging: every package folder is listed, and an installed wheel finds its scenes."""

import subprocess
import sys
import zipfile
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_folder_is_in_pyproject():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(config["tool"]["setuptools"]["packages"])
    found = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for p in (ROOT / "objnav_env").rglob("__init__.py")
    }
    # agents/ ships as objnav_env.agents ([tool.setuptools.package-dir])
    found |= {
        ".".join(("objnav_env", *p.parent.relative_to(ROOT).parts))
        for p in (ROOT / "agents").rglob("__init__.py")
    }
    found = {name for name in found if "__pycache__" not in name}
    assert found <= listed, f"add these packages to pyproject.toml: {sorted(found - listed)}"
    assert "objnav_env.scenes" in listed


def test_every_pipelines_command_is_installed_once_in_at_most_twelve_commands():
    import ast

    from objnav_env.pipelines._launch import GROUPS

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    commands = sorted(
        path.stem
        for path in (ROOT / "objnav_env" / "pipelines").glob("*.py")
        if not path.stem.startswith("_")
        and any(
            isinstance(n, ast.FunctionDef) and n.name == "main"
            for n in ast.parse(path.read_text()).body
        )
    )
    assert {"evaluate", "train", "tune_methods"} <= set(commands)
    reached = []
    for name, target in scripts.items():
        module, _, function = target.partition(":")
        if name == "objnav-pipelines":
            assert target == "objnav_env.pipelines.__main__:main"
        elif function.endswith("_group"):
            group = function.removesuffix("_group")
            assert name == f"objnav-{group}" and module == "objnav_env.pipelines._launch"
            reached += GROUPS[group].values()
        else:
            assert name == f"objnav-{function.replace('_', '-')}"
            reached.append(function)
    assert sorted(reached) == commands  # each command module once, none left out
    assert len(scripts) <= 12


def test_installed_scripts_run(tmp_path):
    """The editable install's console scripts start (``pip install -e .`` wrote them)."""
    bin_dir = Path(sys.executable).parent
    for name in ("objnav-evaluate", "objnav-train", "objnav-pipelines", "objnav-fit"):
        script = bin_dir / name
        if not script.is_file():
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pip",
                    "install",
                    "-e",
                    str(ROOT),
                    "--no-deps",
                    "--no-build-isolation",
                    "-q",
                ],
                check=True,
            )
        result = subprocess.run(
            [str(script), "--help"], capture_output=True, text=True, cwd=tmp_path
        )
        assert result.returncode == 0 and "usage:" in result.stdout, (name, result.stderr[-500:])


def test_wheel_ships_scenes_and_finds_them(tmp_path):
    """Build a wheel, unpack it somewhere else, and load a val episode from it."""
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
    )
    wheel = next(tmp_path.glob("objnav_env-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "objnav_env/scenes/val/episodes.json" in names
    assert "objnav_env/agents/ppo/checkpoints/ppo_gt.zip" in names
    assert "objnav_env/agents/ppo/scratch.json" in names  # train.py --config scratch
    assert "objnav_env/agents/found/seg_rgbd_weighted_averaging.search.json" in names
    assert "objnav_env/evaluation/paper_results.json" in names  # the paper's tables
    assert not [n for n in names if n.startswith("agents/")], "no top-level agents package"
    assert any(n.startswith("objnav_env/scenes/train/train_") for n in names)
    target = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(target)
    script = (
        "import importlib.util, objnav_env, objnav_env.scene.dataset.library as l; "
        "from objnav_env.agents import POLICIES; assert 'ppo' in POLICIES; "
        "assert importlib.util.find_spec('agents') is None; "
        "from objnav_env.agents.ppo.settings import PPOSettings; "
        "assert PPOSettings.load('scratch').total_steps == 2_000_000; "
        "from objnav_env.evaluation.paper import load_paper_results; "
        "assert load_paper_results()['citation']['title'].startswith('Perception Matters'); "
        f"d = l.dataset_dir(); print(d); assert str(d).startswith({str(target)!r}), d; "
        "print(len(l.load_split('val').episodes))"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        cwd=tmp_path,
        env={"PYTHONPATH": str(target)},
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.split()[-1]) >= 300
