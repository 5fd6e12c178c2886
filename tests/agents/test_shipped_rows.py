"""A shipped agent's main RL row reproduces from its checkpoint: the first episodes of the row,
re-run with the shipped checkpoint by name, give the shipped per-episode records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import evaluate
from objnav_env.agents.ppo.policy import CHECKPOINT_DIR
from objnav_env.evaluation.identity import file_digest

ROOT = Path(__file__).resolve().parents[2]

#: checkpoint name -> (results file of its main row, perception, method)
MAIN_ROWS = {
    "ppo_loop_random": (
        "docs/results/rl/ppo_loop_random_seg_rgbd_methods.json",
        "seg_rgbd",
        "hits_views",
    ),
}


@pytest.mark.parametrize("name", sorted(MAIN_ROWS))
@pytest.mark.parametrize("episodes", [5, pytest.param(20, marks=pytest.mark.slow)])
def test_the_first_episodes_of_the_main_row_reproduce_from_the_shipped_checkpoint(
    name, episodes, tmp_path
):
    """The first 5 episodes in the default run (about 9 s), all 20 that the issue asks for with
    ``-m slow`` (about 35 s)."""
    results, perception, method = MAIN_ROWS[name]
    shipped = json.loads((ROOT / results).read_text())
    key = f"ppo/{perception}/{method}"
    # the row was run with exactly the file that ships under this name
    digest = shipped["settings"]["fingerprint"]["checkpoints"][method]
    assert file_digest(CHECKPOINT_DIR / f"{name}.zip") == digest

    out = tmp_path / "rerun.json"
    evaluate.main(
        f"--policy ppo --checkpoint {name} --perception {perception} --methods {method} "
        f"--split val --episodes {episodes} --max-steps 500 --no-progress --out {out}".split()
    )
    rerun = json.loads(out.read_text())["episodes"][key]
    expected = shipped["episodes"][key][:episodes]
    differing = [
        (index, sorted(k for k in old if old[k] != new.get(k)))
        for index, (old, new) in enumerate(zip(expected, rerun, strict=True))
        if any(old[k] != new.get(k) for k in old)
    ]
    assert not differing, f"episodes (index, fields) that differ from {results}: {differing}"
    successes = sum(record["success"] for record in rerun)
    assert 0 < successes < episodes  # the rows compared hold both outcomes
