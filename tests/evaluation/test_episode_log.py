"""Crash-safe evaluation: the episode log, and evaluations killed with SIGKILL at random
points that ``--resume`` finishes with the file of an uninterrupted run."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers import start_stoppable, stop_when_ready
from objnav_env.evaluation.episode_log import (
    EpisodeLog,
    check_header,
    log_path,
    logged_episodes,
    read_log,
)

ROOT = Path(__file__).resolve().parents[2]
#: A perception-dependent policy: one rollout per method, so a kill can fall between methods.
COMMAND = [
    "--policy",
    "frontier",
    "--perception",
    "noisy",
    "--methods",
    "latest,averaging",
    "--episodes",
    "4",
    "--max-steps",
    "40",
]


def test_log_round_trips_and_ignores_a_line_cut_short(tmp_path):
    path = tmp_path / "x.episodes.jsonl"
    with EpisodeLog(path, {"policy": "p"}) as log:
        log(0, {"a": {"success": 1.0}})
        log(2, {"a": {"success": 0.0}, "b": {"success": 1.0}})
    with path.open("a") as stream:
        stream.write('{"index": 3, "reco')  # a kill in the middle of a write
    header, records = read_log(path)
    assert header == {"policy": "p"} and records == {
        "a": {0: {"success": 1.0}, 2: {"success": 0.0}},
        "b": {2: {"success": 1.0}},
    }
    with EpisodeLog(path, {"policy": "p"}, append=True) as log:
        log(3, {"a": {"success": 1.0}})
    assert read_log(path)[1]["a"][3] == {"success": 1.0}
    assert log_path(tmp_path / "r.json") == tmp_path / "r.episodes.jsonl"
    (tmp_path / "bad.jsonl").write_text('{"index": 0}\n')
    with pytest.raises(ValueError, match="not an episode log"):
        read_log(tmp_path / "bad.jsonl")


def test_a_header_of_another_evaluation_is_refused_naming_every_field_that_differs(tmp_path):
    logged = {
        "policy": "p",
        "settings": {"env_options": {"task": {"max_steps": 20}}},
        "tuning": "a",
    }
    mine = {"policy": "q", "settings": {"env_options": {"task": {"max_steps": 40}}}, "tuning": "a"}
    with pytest.raises(ValueError) as caught:
        check_header(tmp_path / "x.episodes.jsonl", logged, mine)
    message = str(caught.value)
    assert "policy: 'p' (this run: 'q')" in message
    assert "settings.env_options.task.max_steps: 20 (this run: 40)" in message
    assert "tuning" not in message  # equal fields are not named
    check_header(tmp_path / "x.episodes.jsonl", logged, logged)  # the same evaluation passes


def test_a_damaged_line_inside_the_log_is_named_and_every_good_line_kept(tmp_path):
    """A damaged line in the middle (a disk error, an edit) used to drop it and every episode
    after it without a word."""
    path = tmp_path / "x.episodes.jsonl"
    with EpisodeLog(path, {"policy": "p"}) as log:
        for index in range(4):
            log(index, {"a": {"success": float(index)}})
    lines = path.read_text().splitlines()
    lines[2] = lines[2][:15] + "#garbage"  # episode 1's line
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(UserWarning, match=r"x\.episodes\.jsonl, line 3, is damaged"):
        _, records = read_log(path)
    assert sorted(records["a"]) == [0, 2, 3]


def _run(arguments: list[str]) -> subprocess.Popen:
    return start_stoppable(
        [sys.executable, str(ROOT / "evaluate.py"), *arguments, "--no-progress"], ROOT
    )


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> dict:
    """The uninterrupted run, in this process (the runs stopped and resumed are the ones that
    need a process of their own)."""
    from objnav_env.pipelines.evaluate import main

    out = tmp_path_factory.mktemp("once") / "once.json"
    main([*COMMAND, "--out", str(out), "--no-progress"])
    return json.loads(out.read_text())


@pytest.mark.parametrize("seed", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_an_evaluation_killed_at_a_random_point_resumes_to_the_same_file(
    tmp_path, uninterrupted, seed
):
    out = tmp_path / "killed.json"
    chance = random.Random(seed)
    logged_before_kill = chance.randint(1, 6)  # of 8 episode records (2 methods x 4 episodes)
    process = _run([*COMMAND, "--out", str(out)])
    deadline = time.time() + 300
    while logged_episodes(log_path(out)) < logged_before_kill and time.time() < deadline:
        assert process.poll() is None, process.stderr.read()[-2000:]
        time.sleep(0.05)
    time.sleep(chance.uniform(0.0, 0.5))  # anywhere in the next episode
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not out.exists()  # the results file only ever appears complete
    assert 1 <= logged_episodes(log_path(out)) < 8
    resumed = _run([*COMMAND, "--out", str(out), "--resume"])
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()[-2000:]
    final = json.loads(out.read_text())
    for key in ("rows", "episodes", "settings"):
        assert final[key] == uninterrupted[key], key


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_evaluation_says_how_to_go_on_in_one_line_and_resumes(
    tmp_path, uninterrupted, stop
):
    out = tmp_path / "stopped.json"
    process = _run([*COMMAND, "--out", str(out)])
    line = stop_when_ready(process, lambda: logged_episodes(log_path(out)) >= 2, stop, 300)
    assert f"stopped by {stop.name}" in line and "--resume" in line and str(log_path(out)) in line
    assert not out.exists()
    resumed = _run([*COMMAND, "--out", str(out), "--resume"])
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()[-2000:]
    final = json.loads(out.read_text())
    for key in ("rows", "episodes", "settings"):
        assert final[key] == uninterrupted[key], key
