"""``objnav-paper`` in miniature: every table, the fidelity report and the figures, and a
second run that finishes from the episode logs instead of running the episodes again."""

from __future__ import annotations

import json

from objnav_env.evaluation.episode_log import log_path
from objnav_env.pipelines.paper import main

TINY = [
    "--models",
    "noisy",
    "--sp-episodes",
    "2",
    "--rl-perception",
    "noisy",
    "--rl-episodes",
    "1",
    "--rl-max-steps",
    "10",
    "--no-progress",
]


def test_the_paper_run_writes_every_table_and_resumes_from_its_logs(tmp_path, capsys):
    main(["--out", str(tmp_path), *TINY])
    sp, rl = tmp_path / "shortest_path_noisy.json", tmp_path / "rl" / "ppo_scratch_noisy_all.json"
    first = {path: json.loads(path.read_text()) for path in (sp, rl)}
    assert first[sp]["rows"][0]["episodes"] == 2 and len(first[rl]["rows"]) > 3
    assert "ppo (ppo_scratch)" in (tmp_path / "paper_fidelity.md").read_text()
    figures = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert figures == [
        "failures_ppo_scratch_noisy_all.png",
        "perception_gap_ppo_scratch_noisy_all.png",
        "perception_gap_shortest_path_noisy.png",
    ]
    logged = log_path(rl).read_text()
    rl.unlink()  # a kill after the last episode, before the results were written
    capsys.readouterr()
    main(["--out", str(tmp_path), *TINY])
    assert log_path(rl).read_text() == logged  # no episode ran again
    for path, content in first.items():
        again = json.loads(path.read_text())
        assert {k: again[k] for k in ("rows", "episodes", "settings")} == {
            k: content[k] for k in ("rows", "episodes", "settings")
        }
