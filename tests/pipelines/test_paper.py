"""``objnav-paper`` in miniature: every table, the fidelity report and the figures, and a
second run that finishes from the episode logs instead of running the episodes again."""

from __future__ import annotations

import json

from objnav_env.evaluation.episode_log import log_path
from objnav_env.pipelines.paper import (
    RL_ROLLOUT_COST,
    STUBBORN_METHODS,
    RunProgress,
    Stage,
    build_parser,
    main,
    plan,
)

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


def test_the_released_stubborn_tables_are_planned_where_its_classifier_ships():
    args = build_parser().parse_args(["--models", "noisy,seg_rgbd,seg_rgbd_fov58"])
    names = [stage.name for stage in plan(args)]
    assert names == [
        "shortest_path_noisy",
        "shortest_path_seg_rgbd",
        "shortest_path_seg_rgbd_fov58",
        "shortest_path_seg_rgbd_stubborn",  # noisy has no released-Stubborn classifier
        "shortest_path_seg_rgbd_fov58_stubborn",
        "ppo_scratch_seg_rgbd_all",
    ]
    stubborn = plan(args)[3]
    methods = stubborn.arguments[stubborn.arguments.index("--methods") + 1]
    assert stubborn.stand_in and methods == STUBBORN_METHODS
    args = build_parser().parse_args(["--models", "seg_rgbd", "--no-released-stubborn"])
    assert [stage.name for stage in plan(args)] == [
        "shortest_path_seg_rgbd",
        "ppo_scratch_seg_rgbd_all",
    ]


def test_the_released_stubborn_report_stands_its_rows_in_for_the_papers(tmp_path):
    tiny = ["--models", "seg_rgbd", "--sp-episodes", "2", *TINY[4:]]
    main(["--out", str(tmp_path), *tiny])
    released = json.loads((tmp_path / "shortest_path_seg_rgbd_stubborn.json").read_text())
    assert [row["method"] for row in released["rows"]] == STUBBORN_METHODS.split(",")
    main_table = json.loads((tmp_path / "shortest_path_seg_rgbd.json").read_text())
    ours = {row["method"]: row for row in main_table["rows"]}["stubborn/uncalibrated"]
    same = ("SR", "FPR", "FNR", "SPL")  # the same episodes and the same Stubborn
    assert {k: released["rows"][0][k] for k in same} == {k: ours[k] for k in same}
    report = (tmp_path / "paper_fidelity_stubborn_released.md").read_text()
    assert "--stand-in stubborn=stubborn_released" in report and "ppo (ppo_scratch)" not in report
    assert "_stubborn.json" not in (tmp_path / "paper_fidelity.md").read_text()
    assert not list((tmp_path / "figures").glob("*_stubborn.png"))


def test_the_progress_bar_weighs_each_rollout_by_its_stage_cost(capsys):
    stages = [Stage("sp", (), 4), Stage("rl", (), 2, "rl", cost=2.5)]
    progress = RunProgress(stages, done=[4, 1])  # a resumed run: SP done, one RL rollout
    assert progress.bar.total == 9.0 and progress.bar.n == 6.5
    progress.start(stages[1])
    progress.episode()
    assert progress.bar.n == 9.0 and progress.rollouts == progress.total == 6
    progress.close()
    assert "6/6 rollouts, rl" in capsys.readouterr().err
    args = build_parser().parse_args(["--models", "noisy", "--rl-max-steps", "100"])
    assert [stage.cost for stage in plan(args)] == [1.0, RL_ROLLOUT_COST / 5]
