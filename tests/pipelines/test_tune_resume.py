"""Tuning keeps its trials in Optuna's SQLite storage: a search killed with SIGKILL goes on
from its complete trials and ends with the parameters of an uninterrupted search."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARGUMENTS = [
    "--perception",
    "gt",
    "--methods",
    "hits_views",
    "--trials",
    "4",
    "--batch",
    "2",
    "--episodes",
    "2",
    "--max-steps",
    "40",
    "--no-progress",
]


def _tune(out: Path, storage: Path) -> subprocess.Popen:
    command = [
        sys.executable,
        "-m",
        "objnav_env.pipelines.tune_methods",
        *ARGUMENTS,
        "--out",
        str(out),
        "--storage",
        str(storage),
    ]
    return subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )


def _complete_trials(storage: Path) -> int:
    if not storage.is_file():
        return 0
    try:
        with sqlite3.connect(storage) as connection:
            return connection.execute(
                "SELECT count(*) FROM trials WHERE state = 'COMPLETE'"
            ).fetchone()[0]
    except sqlite3.OperationalError:  # the tables are being created
        return 0


@pytest.mark.slow  # a killed and a resumed search (~20 s; the CPU budget)
def test_a_search_killed_after_its_first_round_resumes_to_the_same_result(tmp_path):
    from objnav_env.pipelines.tune_methods import main

    # The uninterrupted search runs in this process (its result is the reference; the kill and
    # the resume are what need a separate process).
    main([*ARGUMENTS, "--out", str(tmp_path / "once.json"), "--storage", str(tmp_path / "once.db")])
    process = _tune(tmp_path / "killed.json", tmp_path / "killed.db")
    deadline = time.time() + 300
    while _complete_trials(tmp_path / "killed.db") < 2 and time.time() < deadline:
        assert process.poll() is None, process.stderr.read()[-2000:]
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert (
        not (tmp_path / "killed.json").exists()
        and 2 <= _complete_trials(tmp_path / "killed.db") < 4
    )
    resumed = _tune(tmp_path / "killed.json", tmp_path / "killed.db")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()[-2000:]
    expected, got = (
        json.loads((tmp_path / name).read_text())["rows"] for name in ("once.json", "killed.json")
    )
    assert got == expected and len(got["hits_views"]["history"]) == 4


def test_a_ppo_checkpoint_tunes_the_agent_profile(tmp_path):
    """``--tuning agent`` (its profile's policy: ``--policy ppo --checkpoint ppo_scratch``): the
    checkpoint's success is the objective (the env is made the way the checkpoint needs it)
    and the file says so."""
    import pytest

    from objnav_env.pipelines.tune_methods import main

    out = tmp_path / "seg_rgbd.agent.json"
    common = ["--perception", "noisy", "--methods", "averaging", "--episodes", "1", "--storage"]
    common.append(str(tmp_path / "study.db"))
    main(
        [*common, "--trials", "1", "--max-steps", "5", "--tuning", "agent"]
        + ["--out", str(out), "--no-progress"]
    )
    document = json.loads(out.read_text())
    assert document["checkpoint"] == "ppo_scratch" and document["policy"] == "ppo"
    assert set(document["rows"]) == {"averaging"}
    with pytest.raises(SystemExit):  # the expert's profile is not tuned with another policy
        main([*common, "--policy", "ppo", "--tuning", "shortest_path", "--out", str(out)])
