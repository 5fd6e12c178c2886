"""``train.py`` as a user runs it: a resume trains with the run's own settings, a rerun never
overwrites a run, and finished runs, corrupt checkpoints and missing warm starts each end in
one clear line."""

from __future__ import annotations

import json

import pytest

from helpers import TINY_PPO
from objnav_env.agents.ppo.policy import checkpoint_steps
from objnav_env.agents.ppo.settings import PPOSettings
from objnav_env.pipelines.train import main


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
    assert "n_steps: 32 (this run: 64)" in error
    main(["--out", str(out), "--resume", "--total-steps", "96", "--no-eval", "--no-progress"])
    assert (
        "resuming" in (warning := capsys.readouterr().err)
        and "total_steps: 64 (now: 96)" in warning
    )
    assert checkpoint_steps(out / "latest.zip") == 96
    assert PPOSettings.load(out / "settings.json").n_steps == 32  # kept, not the config's 64
