"""Every script in examples/ runs (with small settings) and writes what it says it writes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
EXAMPLES = ROOT / "examples"

# script → (arguments given a temporary folder, files it must write there)
RUNS: dict[str, tuple[list[str], list[str]]] = {
    "01_make_env.py": (["--steps", "3", "--out", "{tmp}/frame.png"], ["frame.png"]),
    "02_perception_and_methods.py": (["--episodes", "1", "--max-steps", "15"], []),
    "03_train_ppo.py": (
        ["--steps", "64", "--envs", "1", "--episodes", "1", "--out", "{tmp}/ppo"],
        ["ppo/latest.zip"],
    ),
    "04_evaluate.py": (
        ["--episodes", "1", "--max-steps", "20", "--out", "{tmp}/results.json"],
        ["results.json"],
    ),
    "06_gymnasium_tools.py": (
        ["--steps", "3", "--videos", "{tmp}/videos"],
        ["videos/rl-video-episode-0.mp4"],
    ),
    "07_ray.py": (
        ["--steps", "64", "--episodes", "1", "--out", "{tmp}/ray_ppo"],
        ["ray_ppo/latest.zip"],
    ),
    "08_habitat_export.py": (
        ["--out", "{tmp}/habitat"],
        ["habitat/val/val.json.gz", "habitat/scene_datasets/objnav_env/val/val_000/val_000.glb"],
    ),
    "09_rl_zoo3.py": (
        ["--small", "--steps", "64", "--out", "{tmp}/zoo"],
        ["zoo/ppo/ObjNav-v0_1/ObjNav-v0.zip"],
    ),
    "10_torchrl.py": (["--small", "--steps", "12"], []),
    "11_tianshou.py": (["--small", "--episodes", "2"], []),
    "12_rllib.py": (["--small", "--iterations", "2"], []),
    "play.py": (["--quit-after", "2"], []),
}

# script → modules it needs (an extra of pyproject.toml: ray, integrations, rllib)
NEEDS: dict[str, tuple[str, ...]] = {
    "07_ray.py": ("ray",),
    "09_rl_zoo3.py": ("rl_zoo3",),
    "10_torchrl.py": ("torchrl",),
    "11_tianshou.py": ("tianshou",),
    "12_rllib.py": ("ray.rllib",),
}

# script → what its output must say (the recipes' point: the env's numbers reach the library)
PRINTS: dict[str, str] = {
    "09_rl_zoo3.py": "success rate per evaluation",
    "10_torchrl.py": "ParallelEnv(2)",
    "11_tianshou.py": "2 episodes, 20 steps; success rate",
    "12_rllib.py": "iteration 1: 64 env steps",
}


def _run(script: str, arguments: list[str], tmp: Path) -> subprocess.CompletedProcess:
    environment = {**os.environ, "SDL_VIDEODRIVER": "dummy", "OMP_NUM_THREADS": "1"}
    command = [sys.executable, str(EXAMPLES / script), *(a.format(tmp=tmp) for a in arguments)]
    return subprocess.run(
        command, cwd=ROOT, env=environment, check=False, capture_output=True, text=True, timeout=600
    )


# script → why it runs only with `pytest -m slow` (Ray's start-up; the Ray paths run by default in
# tests/pipelines/test_ray_vec_env.py and tests/evaluation/test_distributed.py)
SLOW: dict[str, str] = {
    "07_ray.py": "starts a local Ray (~26 s on 2 cores)",
    "12_rllib.py": "starts Ray and builds an RLlib PPO algorithm (~27 s on 2 cores)",
    # the CPU-minute budget of the default suite (make test's last line) leaves these out:
    "10_torchrl.py": "torchrl's ParallelEnv of two env processes (~20 s of both cores)",
    "11_tianshou.py": "tianshou's collector over two env processes (~20 s of both cores)",
}


def test_every_example_is_covered():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == set(RUNS) | {"05_plot.py"}  # 05 plots 04's output, run below


@pytest.mark.parametrize(
    "script", [pytest.param(s, marks=pytest.mark.slow) if s in SLOW else s for s in sorted(RUNS)]
)
def test_example_runs(script, tmp_path):
    for module in NEEDS.get(script, ()):
        pytest.importorskip(module)
    if script == "play.py":
        pytest.importorskip("pygame")
    arguments, outputs = RUNS[script]
    done = _run(script, arguments, tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert PRINTS.get(script, "") in done.stdout, done.stdout[-3000:]
    for name in outputs:
        assert (tmp_path / name).is_file(), name
    if script == "04_evaluate.py":
        plotted = _run(
            "05_plot.py",
            [str(tmp_path / "results.json"), "--out", str(tmp_path / "results.png")],
            tmp_path,
        )
        assert plotted.returncode == 0, plotted.stderr[-3000:]
        assert (tmp_path / "results.png").stat().st_size > 1000
