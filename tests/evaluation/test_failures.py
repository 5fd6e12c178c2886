"""The failure breakdown: hand-built episode records whose class is known, the confusion
table, the command and its figure."""

from __future__ import annotations

import json

import pytest

from objnav_env.core.metrics import TELEMETRY_KEYS
from objnav_env.evaluation.failures import (
    FAILURE_CLASSES,
    candidate_class,
    confusion,
    failure_breakdown,
    failure_class,
)
from objnav_env.pipelines.failures import main

NEVER = -1.0


def record(
    success=0.0,
    fp=0.0,
    seen=NEVER,
    mapped=NEVER,
    true=NEVER,
    false=NEVER,
    decided=NEVER,
    accepted="",
    views=NEVER,
    target="sofa",
    **extra,
):
    """An episode record with the telemetry of the story its arguments tell."""
    return {
        "success": success,
        "found_false_positive": fp,
        "found_false_negative": float(decided < 0),
        "target": target,
        "first_seen": seen,
        "seen_steps": 0.0 if seen < 0 else 3.0,
        "path_to_first_seen": NEVER if seen < 0 else 2.5,
        "first_mapped": mapped,
        "first_true": true,
        "first_false": false,
        "decided_step": decided,
        "accepted_instance": NEVER if decided < 0 else 4.0,
        "accepted_category": accepted,
        "views_of_accepted": views,
        **extra,
    }


@pytest.mark.parametrize(
    "episode, expected",
    [
        (record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa", views=9), "success"),
        # A chair accepted at step 12, the sofa first in view at 30 (or never).
        (record(fp=1.0, false=10, decided=12, accepted="chair", seen=30), "false_before_seen"),
        (record(fp=1.0, false=10, decided=12, accepted="chair"), "false_before_seen"),
        # ... or in view at step 12, the step of the decision itself: after.
        (record(fp=1.0, false=10, decided=12, accepted="chair", seen=12), "false_after_seen"),
        (
            record(fp=1.0, seen=3, mapped=4, false=10, decided=40, accepted="bed"),
            "false_after_seen",
        ),
        (record(), "never_seen"),
        (record(seen=8), "seen_not_mapped"),
        (record(seen=8, mapped=9), "mapped_not_accepted"),
        (record(seen=8, mapped=9, true=15), "accepted_not_reached"),
        # Mapped from a glimpse below the in-view threshold: the furthest the goal got counts.
        (record(mapped=9), "mapped_not_accepted"),
        (record(mapped=9, true=9), "accepted_not_reached"),
        # A false cell that passed the rule without a decision is no false decision.
        (record(seen=8, false=3), "seen_not_mapped"),
    ],
)
def test_each_episode_falls_in_its_class(episode, expected):
    assert failure_class(episode) == expected


def test_records_without_telemetry_are_refused_with_the_fix():
    old = {"success": 0.0, "found_false_positive": 1.0, "episode_id": "val_000_001"}
    with pytest.raises(ValueError, match="val_000_001.*re-run the evaluation"):
        failure_class(old)


def test_breakdown_shares_sum_to_100_with_decision_views():
    records = [
        record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa", views=9),
        record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa", views=5),
        record(fp=1.0, false=10, decided=12, accepted="chair", views=2),
        record(seen=8),
    ]
    breakdown = failure_breakdown(records)
    assert breakdown["episodes"] == 4 and breakdown["success"] == 50.0
    assert breakdown["false_before_seen"] == breakdown["seen_not_mapped"] == 25.0
    assert sum(breakdown[c] for c in FAILURE_CLASSES) == 100.0
    assert (breakdown["views_true"], breakdown["views_false"]) == (7.0, 2.0)
    assert breakdown["first_seen_path"] == 2.5
    with pytest.raises(ValueError, match="no episode records"):
        failure_breakdown([])


def test_confusion_counts_what_decisions_accepted_by_target():
    records = [
        record(1.0, decided=20, accepted="sofa"),
        record(fp=1.0, decided=12, accepted="chair"),
        record(fp=1.0, decided=12, accepted="chair"),
        record(fp=1.0, decided=12, accepted="shelf", target="toilet"),
        record(fp=1.0, decided=12, accepted="", target="toilet"),  # raised on no target cell
        record(),  # no decision: not in the table
    ]
    table = confusion(records)
    assert table["sofa"] == {"sofa": 1, "chair": 2}
    assert table["toilet"] == {"shelf": 1, "nothing": 1}
    assert confusion(records, false_only=True)["sofa"] == {"chair": 2}


@pytest.mark.parametrize(
    "episode, expected",
    [
        (record(1.0, decided=3, gave_up_budget=1), "success"),
        (record(fp=1.0, decided=3, gave_up_budget=1), "false_decision"),
        (record(gave_up_viewpoints=2, verifying_at_end=1), "no_decision_gave_up"),
        (record(verifying_at_end=1), "no_decision_verifying"),
        (record(), "no_decision_unseen"),
    ],
)
def test_the_candidate_log_classes(episode, expected):
    assert candidate_class(episode) == expected


def test_the_command_prints_tables_and_draws_the_figure(tmp_path, capsys):
    records = [
        record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa", views=9),
        record(fp=1.0, false=10, decided=12, accepted="chair", views=2),
    ]
    results = tmp_path / "shortest_path_seg_rgbd.json"
    results.write_text(
        json.dumps(
            {
                "rows": [],
                "episodes": {
                    "shortest_path/seg_rgbd/latest": records,
                    "shortest_path/gt/ground_truth": records[:1],
                },
            }
        )
    )
    figure, exposure = tmp_path / "failures.png", tmp_path / "exposure.png"
    main(
        [
            str(results),
            "--confusion",
            "--figure",
            str(figure),
            "--exposure-figure",
            str(exposure),
            "--json",
            str(tmp_path / "b.json"),
        ]
    )
    out = capsys.readouterr().out
    assert (
        "| shortest_path_seg_rgbd: shortest_path/seg_rgbd/latest | 2 | 50.0 | 50.0 | 0.0 |" in out
    )
    assert "| sofa | 1 |" in out  # the confusion of the false decision: a chair for a sofa
    assert figure.stat().st_size > 5_000 and exposure.stat().st_size > 5_000
    saved = json.loads((tmp_path / "b.json").read_text())
    assert saved["shortest_path_seg_rgbd: shortest_path/gt/ground_truth"]["success"] == 100.0
    latest = saved["shortest_path_seg_rgbd: shortest_path/seg_rgbd/latest"]
    assert (latest["false_exposed"], latest["false_taken"]) == (50.0, 100.0)
    main([str(results), "--select", "ground_truth"])
    assert "seg_rgbd/latest" not in capsys.readouterr().out


def test_the_command_names_bad_files(tmp_path, capsys):
    (tmp_path / "bad.json").write_text("{")
    for path in ("bad.json", "missing.json"):
        with pytest.raises(SystemExit):
            main([str(tmp_path / path)])
        assert path in capsys.readouterr().err
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"episodes": {"a/b/latest": [{"success": 1.0}]}}))
    main([str(old)])
    captured = capsys.readouterr()
    assert "without telemetry" in captured.err and "| old: a/b/latest | –" in captured.out
    assert set(TELEMETRY_KEYS) >= {"first_seen", "decided_step", "accepted_category"}


def test_false_exposure_splits_the_false_positive_rate_into_map_and_policy():
    records = [
        # exposed, and decided on the look-alike
        record(fp=1.0, false=10, decided=12, accepted="chair"),
        # exposed, but went on to the goal
        record(1.0, seen=5, mapped=6, true=6, false=3, decided=20, accepted="sofa"),
        # exposed, no decision at all
        record(seen=8, false=3),
        # never exposed
        record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa"),
    ]
    breakdown = failure_breakdown(records)
    assert breakdown["false_exposed"] == 75.0
    assert breakdown["false_taken"] == pytest.approx(100.0 / 3, abs=0.05)
    fpr = 100.0 * sum(r["found_false_positive"] for r in records) / len(records)
    assert fpr == pytest.approx(
        breakdown["false_exposed"] * breakdown["false_taken"] / 100, abs=0.1
    )
    clean = failure_breakdown([record(1.0, seen=5, mapped=6, true=6, decided=20)])
    assert clean["false_exposed"] == 0.0 and clean["false_taken"] != clean["false_taken"]  # NaN


def test_exposure_by_order_tells_a_look_alike_seen_first_from_one_after_the_goal(tmp_path, capsys):
    records = [
        # a look-alike accepted at 10, the goal never in view: taken
        record(fp=1.0, false=10, decided=12, accepted="chair"),
        # a look-alike accepted at 3, the goal first in view at 5: went on to the goal
        record(1.0, seen=5, mapped=6, true=6, false=3, decided=20, accepted="sofa"),
        # the goal in view at 2, a look-alike accepted at 7 and taken
        record(fp=1.0, seen=2, false=7, decided=9, accepted="table"),
        # the goal in view at 4 and the look-alike at the same step: goal first, not taken
        record(seen=4, false=4),
        # never exposed
        record(1.0, seen=5, mapped=6, true=6, decided=20, accepted="sofa"),
    ]
    breakdown = failure_breakdown(records)
    assert breakdown["lookalike_first"] == 40.0 and breakdown["taken_lookalike_first"] == 50.0
    assert breakdown["goal_first"] == 40.0 and breakdown["taken_goal_first"] == 50.0
    # the two groups are the exposed episodes
    assert breakdown["lookalike_first"] + breakdown["goal_first"] == breakdown["false_exposed"]
    clean = failure_breakdown([record(1.0, seen=5, mapped=6, true=6, decided=20)])
    assert (
        clean["lookalike_first"] == 0.0
        and clean["taken_lookalike_first"] != clean["taken_lookalike_first"]
    )

    results = tmp_path / "run.json"
    results.write_text(
        json.dumps({"rows": [], "episodes": {"ppo/seg_rgbd/weighted_averaging": records}})
    )
    main([str(results), "--order"])
    printed = capsys.readouterr().out
    assert "| run: ppo/seg_rgbd/weighted_averaging | 5 | 40.0 | 50.0 | 40.0 | 50.0 |" in printed
