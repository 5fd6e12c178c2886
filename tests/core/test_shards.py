"""Per-episode shards of a data collection, and imitation collection killed with SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from objnav_env.core.shards import EpisodeShards

ROOT = Path(__file__).resolve().parents[2]


def test_shards_round_trip_and_refuse_another_collection(tmp_path):
    shards = EpisodeShards(tmp_path / "parts", {"seed": 1})
    assert not shards.has(3)
    shards.save(3, {"x": np.arange(4), "flag": np.float64(1.0)})
    again = EpisodeShards(tmp_path / "parts", {"seed": 1})
    assert (
        again.has(3)
        and np.array_equal(again.load(3)["x"], np.arange(4))
        and not list((tmp_path / "parts").glob(".*"))
    )
    with pytest.raises(ValueError, match="holds shards of another collection"):
        EpisodeShards(tmp_path / "parts", {"seed": 2})


def _arguments(out: Path, config: Path) -> list[str]:
    return [
        "collect",
        "--episodes",
        "0:4",
        "--max-steps",
        "25",
        "--out",
        str(out),
        "--config",
        str(config),
        "--no-progress",
    ]


def _collect(out: Path, config: Path) -> subprocess.Popen:
    command = [sys.executable, "-m", "objnav_env.pipelines.ppo_imitation", *_arguments(out, config)]
    return subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )


def _collect_here(out: Path, config: Path) -> None:
    """The same collection in this process (it sets torch's thread count; put back after)."""
    import torch

    from objnav_env.pipelines.ppo_imitation import main

    threads = torch.get_num_threads()
    try:
        main(_arguments(out, config))
    finally:
        torch.set_num_threads(threads)


def test_imitation_collection_killed_midway_resumes_to_the_same_samples(tmp_path):
    config = tmp_path / "settings.json"
    config.write_text(
        json.dumps(
            {
                "env_options": {
                    "perception": "gt",
                    "ego_maps": {"pixels": 16},
                    "width": 64,
                    "height": 48,
                }
            }
        )
    )
    once = tmp_path / "once.npz"
    _collect_here(once, config)  # the uninterrupted reference; the kill needs its own process
    killed = tmp_path / "killed.npz"
    process = _collect(killed, config)
    parts = tmp_path / "killed.npz.parts"
    deadline = time.time() + 300
    while not list(parts.glob("episode_*.npz")) and time.time() < deadline:
        assert process.poll() is None, process.stderr.read()[-2000:]
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not killed.exists() and 1 <= len(list(parts.glob("episode_*.npz"))) < 4
    resumed = _collect(killed, config)
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()[-2000:]
    with np.load(once) as a, np.load(killed) as b:
        assert sorted(a.files) == sorted(b.files)
        for key in a.files:
            assert np.array_equal(a[key], b[key]), key
    assert not parts.exists()
