"""``train.py`` as a user runs it: a resume trains with the run's own settings, a rerun never
overwrites a run, and finished runs, corrupt checkpoints and missing warm starts each end in
one clear line."""

from __future__ import annotations

import json
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest

from helpers import TINY_PPO, start_stoppable, stop_when_ready
from objnav_env.agents.ppo.policy import checkpoint_steps
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.pipelines.train import main

ROOT = Path(__file__).resolve().parents[2]


def _refusal(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as stopped:
        main(argv)
    assert stopped.value.code == 2
    error = capsys.readouterr().err
    assert "Traceback" not in error
    return error


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 64-step run started with ``--n-steps 32``, a flag its config does not have."""
    folder = tmp_path_factory.mktemp("train_cli")
    config = folder / "tiny.json"
    config.write_text(json.dumps({**TINY_PPO, "total_steps": 64, "checkpoint_every": 32}))
    out = folder / "run"
    main(
        [
            "--config",
            str(config),
            "--out",
            str(out),
            "--n-steps",
            "32",
            "--no-eval",
            "--no-progress",
        ]
    )
    return config, out


def test_resume_keeps_the_run_settings_and_lists_what_a_flag_changes(run, capsys):
    """``--config X --resume`` used to reload X over the run's own settings: a run started with
    ``--n-steps 128`` went on with X's 256, without a word."""
    config, out = run
    error = _refusal(["--config", str(config), "--out", str(out), "--resume", "--no-eval"], capsys)
    assert (
        f"--config {config} is not the settings {out / 'settings.json'} the run started with"
        in error
    )
    assert "n_steps: 32 (--config: 64)" in error  # the run's value, then the config's
    main(["--out", str(out), "--resume", "--total-steps", "96", "--no-eval", "--no-progress"])
    assert (
        "resuming" in (warning := capsys.readouterr().err)
        and "total_steps: 64 (now: 96)" in warning
    )
    assert checkpoint_steps(out / "latest.zip") == 96
    assert PPOSettings.load(out / "settings.json").n_steps == 32  # kept, not the config's 64


def test_a_weights_only_checkpoint_resumes_with_a_warning_that_adam_restarts(run, tmp_path, capsys):
    from objnav_env.pipelines.ppo_card import copy_without_optimizer_moments

    _, out = run
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    copy_without_optimizer_moments(out / "latest.zip", copy / "latest.zip")
    steps = checkpoint_steps(copy / "latest.zip")
    main(
        [
            "--out",
            str(copy),
            "--resume",
            "--total-steps",
            str(steps + 32),
            "--no-eval",
            "--no-progress",
        ]
    )
    assert "holds no optimizer moments" in capsys.readouterr().err
    assert checkpoint_steps(copy / "latest.zip") == steps + 32


def test_every_step_checkpoint_keeps_its_run_state_so_a_resume_from_it_goes_on(
    run, tmp_path, capsys
):
    """A resume from ``checkpoints/step_N.zip`` used to restart the wall time at 0 and the
    direction curriculum at its start: only ``latest.zip`` had a run state beside it."""
    _, out = run
    step = out / "checkpoints" / "step_32.zip"
    state = json.loads(step.with_name("step_32.state.json").read_text())
    assert state["steps"] == 32 and state["wall_s"] > 0
    copy = tmp_path / "run"
    shutil.copytree(out, copy)

    def resume_from_step_32() -> None:
        checkpoint = copy / "checkpoints" / "step_32.zip"
        main(
            [
                "--out",
                str(copy),
                "--resume",
                str(checkpoint),
                "--total-steps",
                "64",
                "--no-eval",
                "--no-progress",
            ]
        )

    resume_from_step_32()
    assert "no run state" not in capsys.readouterr().err
    resumed = json.loads((copy / "latest.state.json").read_text())
    assert resumed["wall_s"] > state["wall_s"] and resumed["steps"] == 64
    (copy / "checkpoints" / "step_32.state.json").unlink()
    resume_from_step_32()
    assert "the wall time and the direction curriculum start again" in capsys.readouterr().err


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_run_says_where_it_goes_on_in_one_line(tmp_path, stop):
    """Ctrl-C used to print a 21-frame ``KeyboardInterrupt`` traceback and no hint."""
    config = tmp_path / "tiny.json"
    config.write_text(json.dumps({**TINY_PPO, "total_steps": 100_000}))
    out = tmp_path / "run"
    process = start_stoppable(
        [sys.executable, str(ROOT / "train.py"), "--config", str(config), "--out", str(out)]
        + ["--no-eval", "--no-progress"],
        ROOT,
    )
    line = stop_when_ready(process, (out / "latest.zip").is_file, stop, 120)
    assert f"train.py: stopped by {stop.name}; {out / 'latest.zip'} (step " in line
    assert f"Go on with: python train.py --out {out} --resume" in line


def test_a_resume_keeps_the_no_eval_the_run_started_with(run, tmp_path, capsys):
    """A resume used to forget ``--no-eval`` and run a silent val evaluation at the end."""
    _, out = run
    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    steps = checkpoint_steps(copy / "latest.zip")
    main(["--out", str(copy), "--resume", "--total-steps", str(steps + 32), "--no-progress"])
    captured = capsys.readouterr()
    assert "without val evaluations, as it started (--no-eval)" in captured.err
    assert not (copy / "curve.json").exists()
    assert captured.out.strip() == f"wrote {copy}/latest.zip"


def test_a_refusal_is_one_line_naming_help(capsys):
    error = _refusal(["--out", "x", "--eval"], capsys)
    assert error.count("\n") == 1 and "usage:" not in error
    assert error.startswith("train.py: error: --eval") or "error: --eval" in error
    assert "--help" in error


def test_every_settings_flag_says_what_it_sets():
    from dataclasses import fields

    from objnav_env.core.docstrings import attribute_docs

    described = attribute_docs(PPOSettings)
    assert [f.name for f in fields(PPOSettings) if not described.get(f.name)] == []


def test_a_stop_before_the_first_checkpoint_keeps_one(tmp_path):
    """Ctrl-C before the first checkpoint used to keep nothing (``nothing to resume``)."""
    config = tmp_path / "tiny.json"
    config.write_text(json.dumps({**TINY_PPO, "total_steps": 100_000, "checkpoint_every": 100_000}))
    out = tmp_path / "run"
    process = start_stoppable(
        [sys.executable, str(ROOT / "train.py"), "--config", str(config), "--out", str(out)]
        + ["--no-eval", "--no-progress"],
        ROOT,
    )
    learning: list[float] = []

    def learning_for_a_while() -> bool:  # the learner has started, and stepped a little
        if not learning and any((out / "tensorboard").rglob("events.*")):
            learning.append(time.time())
        return bool(learning) and time.time() - learning[0] > 3.0

    line = stop_when_ready(process, learning_for_a_while, signal.SIGINT, 120)
    assert f"{out / 'latest.zip'} (step " in line, line
    steps = checkpoint_steps(out / "latest.zip")
    assert 0 < steps < 100_000
