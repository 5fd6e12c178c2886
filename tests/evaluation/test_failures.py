"""The failure breakdown of episode records."""

from __future__ import annotations

import json

import pytest

from objnav_env.evaluation.failures import failure_breakdown, failure_class, main


def record(success=0.0, fp=0.0, **summary):
    return {"success": success, "found_false_positive": fp, **summary}


@pytest.mark.parametrize(
    "episode, expected",
    [
        (record(1.0, candidates=2, gave_up_budget=1), "success"),
        (record(0.0, 1.0, gave_up_budget=1), "false_decision"),
        (record(gave_up_budget=1), "no_decision_gave_up"),
        (record(gave_up_viewpoints=2, verifying_at_end=1), "no_decision_gave_up"),
        (record(candidates=1, verifying_at_end=1), "no_decision_verifying"),
        (record(candidates=0), "no_decision_unseen"),
        (record(), "no_decision_unseen"),  # a policy without a candidate log
    ],
)
def test_each_episode_falls_in_one_class(episode, expected):
    assert failure_class(episode) == expected


def test_breakdown_sums_to_100_and_the_cli_prints_a_row_per_result(tmp_path, capsys):
    records = [record(1.0), record(0.0, 1.0), record(gave_up_budget=1), record()]
    breakdown = failure_breakdown(records)
    assert breakdown["episodes"] == 4 and breakdown["success"] == 25.0
    assert sum(v for k, v in breakdown.items() if k != "episodes") == 100.0
    with pytest.raises(ValueError, match="no episode records"):
        failure_breakdown([])
    (tmp_path / "r.json").write_text(
        json.dumps(
            {"rows": [], "episodes": {"frontier_verify/seg_rgbd/weighted_averaging": records}}
        )
    )
    main([str(tmp_path / "r.json")])
    assert (
        "| r: frontier_verify/seg_rgbd/weighted_averaging | 4 | 25.0 | 25.0 | 25.0 | 0.0 | 25.0 |"
        in capsys.readouterr().out
    )
