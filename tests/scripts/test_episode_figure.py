"""scripts/figures/episode_figure.py draws the README's episode figure."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "figures" / "episode_figure.py"


def test_episode_figure_writes_a_png_of_two_moments(tmp_path):
    out = tmp_path / "episode.png"
    tiny = ["--episode", "1", "--steps", "2,-1", "--width", "64", "--height", "48", "--dpi", "40"]
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--out", str(out), *tiny],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 10_000


def test_episode_figure_refuses_bad_steps():
    done = subprocess.run(
        [sys.executable, str(SCRIPT), "--steps", "a,b"], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 2
    assert "comma-separated ints" in done.stderr
