"""``train_found``: rows from real searches with learned perception, a fitted model that loads
and drives ``frontier_found``, and clear errors."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import objnav_env  # noqa: F401
from objnav_env.agents import POLICIES
from objnav_env.agents.found_decision import FEATURES, FoundModel
from objnav_env.evaluation import evaluate
from objnav_env.pipelines import train_found


@pytest.mark.parametrize("collector", ["rule", "verify_all"])
def test_train_found_fits_a_model_that_frontier_found_runs(tmp_path, collector):
    out = tmp_path / "found.json"
    train_found.main(
        [
            "--perception",
            "seg_rgbd",
            "--method",
            "weighted_averaging",
            "--episodes",
            "5",
            "--max-steps",
            "50",  # ~30-50 positives among ~150 rows either way; 0 < positives < rows is checked
            "--collector",
            collector,
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    model = FoundModel.load(out)
    assert (model.method, model.perception, model.tuning) == (
        "weighted_averaging",
        "seg_rgbd",
        "search",
    )
    note = model.fitted_on
    assert (
        note["episodes"] == 5
        and note["collector"] == collector
        and 0 < note["positives"] < note["rows"]
    )
    assert 0.0 <= note["held_out"]["precision"] <= 1.0
    assert json.loads(out.read_text())["features"] == list(FEATURES)
    assert np.all(np.isfinite(model.weights))
    env = gym.make(
        "objnav_env:ObjNav-v0",
        split="val",
        perception="seg_rgbd",
        method="weighted_averaging",
        tuning="search",
        found_decision="policy",
        max_episode_steps=60,
        task={"max_steps": 60},
    )
    _, records = evaluate(
        env,
        POLICIES.build("frontier_found", env=env, checkpoint=str(out)),
        1,
        {"policy": "frontier_found"},
        progress=False,
    )
    env.close()
    assert records[0]["steps"] <= 60


def test_train_found_refuses_too_few_episodes():
    with pytest.raises(SystemExit):
        train_found.main(["--episodes", "2"])
