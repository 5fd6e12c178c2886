"""Shipping a run as a named checkpoint with its card."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from objnav_env.pipelines import ppo_card

SHIPPED = Path(ppo_card.CHECKPOINT_DIR)


def test_card_names_the_belief_observation_the_training_regime_and_every_final_row(
    tmp_path, monkeypatch
):
    run, out = tmp_path / "run", tmp_path / "checkpoints"
    run.mkdir()
    shutil.copy(SHIPPED / "ppo_gt.zip", run / "best.zip")
    settings = json.loads((SHIPPED / "ppo_gt.json").read_text())
    settings["env_options"]["ego_maps"]["belief"] = True
    (run / "settings.json").write_text(json.dumps(settings))
    curve = [
        {"steps": 0, "SR": 50.0, "SPL": 40.0},
        {"steps": 10, "SR": 60.0, "SPL": 45.0, "actions": "sampled"},
    ]
    (run / "curve.json").write_text(json.dumps(curve))
    monkeypatch.setattr(ppo_card, "CHECKPOINT_DIR", out)
    history = {
        "stages": ["imitation"],
        "cost": {"data": "1 s"},
        "trained_with": "learned perception (`seg_rgbd`)",
    }
    rows = [
        {
            "perception": "gt",
            "method": "ground_truth",
            "episodes": 4,
            "SR": 75.0,
            "FPR": 0.0,
            "FNR": 25.0,
            "SPL": 50.0,
            "SoftSPL": 60.0,
        },
        {
            "perception": "seg_rgbd",
            "method": "weighted_averaging",
            "episodes": 4,
            "SR": 25.0,
            "FPR": 50.0,
            "FNR": 25.0,
            "SPL": 20.0,
            "SoftSPL": 30.0,
        },
    ]
    card = ppo_card.write_card(
        run, "demo", "best", history, {**rows[0], "rows": rows, "command": "evaluate.py ..."}
    )
    text = card.read_text()
    assert (
        "belief" in text
        and "learned perception (`seg_rgbd`)" in text
        and "ground-truth semantics" not in text
    )
    assert (
        "| seg_rgbd | weighted_averaging | 4 | 25.0 |" in text
        and "| gt | ground_truth | 4 | 75.0 |" in text
    )
    assert "| 0 | 50.0 | 40.0 | mean |" in text and "| 10 | 60.0 | 45.0 | sampled |" in text
    assert (out / "demo.zip").is_file() and (out / "demo_curve.png").is_file()


def test_an_imitation_run_ships_its_loss_curve(tmp_path, monkeypatch):
    run, out = tmp_path / "run", tmp_path / "checkpoints"
    run.mkdir()
    shutil.copy(SHIPPED / "ppo_gt.zip", run / "bc0.zip")
    shutil.copy(SHIPPED / "ppo_gt.json", run / "settings.json")
    epochs = [
        {"epoch": 1, "action_mse": 0.0273, "value_mse": 14.5},
        {"epoch": 2, "action_mse": 0.0216, "value_mse": 11.2},
    ]
    (run / "bc0.losses.json").write_text(
        json.dumps({"samples": 100, "learning_rate": 3e-4, "epochs": epochs})
    )
    monkeypatch.setattr(ppo_card, "CHECKPOINT_DIR", out)
    text = ppo_card.write_card(run, "demo", "bc0", {}, None).read_text()
    assert (
        "imitation, 100 samples, learning rate 0.0003" in text and "| 2 | 0.0216 | 11.20 |" in text
    )
    assert (out / "demo_curve.png").stat().st_size > 1000


def test_a_missing_checkpoint_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        ppo_card.main([str(tmp_path), "--name", "demo", "--which", "bc9"])
    assert "bc9.zip" in capsys.readouterr().err


def test_a_weights_only_copy_is_smaller_and_acts_exactly_as_the_checkpoint(tmp_path):
    import numpy as np
    import torch

    from objnav_env.agents.ppo.policy import load_ppo

    source, stripped = SHIPPED / "ppo_scratch.zip", tmp_path / "stripped.zip"
    ppo_card.copy_without_optimizer_moments(source, stripped)
    assert stripped.stat().st_size < 0.6 * source.stat().st_size
    original, copy = load_ppo(source), load_ppo(stripped)
    assert not copy.policy.optimizer.state_dict()["state"]
    assert original.policy.optimizer.state_dict()["state"]
    # same settings (learning rate, betas), so `--init` from either starts alike
    assert (
        copy.policy.optimizer.state_dict()["param_groups"]
        == original.policy.optimizer.state_dict()["param_groups"]
    )
    for (name, a), (_, b) in zip(
        original.policy.state_dict().items(), copy.policy.state_dict().items(), strict=True
    ):
        assert torch.equal(a, b), name
    rng = np.random.default_rng(0)
    space = original.observation_space
    observation = {
        key: rng.uniform(0, 1, (3, *sub.shape)).astype(sub.dtype) for key, sub in space.items()
    }
    for deterministic in (True, False):
        torch.manual_seed(1)
        expected, _ = original.predict(observation, deterministic=deterministic)
        torch.manual_seed(1)
        actual, _ = copy.predict(observation, deterministic=deterministic)
        np.testing.assert_array_equal(expected, actual)


def test_the_command_ships_weights_only_when_asked(tmp_path):
    run, out = tmp_path / "run", tmp_path / "card"
    run.mkdir()
    shutil.copy(SHIPPED / "ppo_scratch.zip", run / "latest.zip")
    shutil.copy(SHIPPED / "ppo_scratch.json", run / "settings.json")
    ppo_card.main([str(run), "--name", "demo", "--which", "latest", "--out", str(out)])
    full = (out / "demo.zip").stat().st_size
    ppo_card.main(
        [str(run), "--name", "demo", "--which", "latest", "--out", str(out), "--weights-only"]
    )
    assert (out / "demo.zip").stat().st_size < 0.6 * full
