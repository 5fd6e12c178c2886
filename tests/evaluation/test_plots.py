"""The figures drawn from result rows."""

from __future__ import annotations

import pytest

from objnav_env.evaluation.plots import (
    in_paper_order,
    main,
    plot_method_bars,
    plot_policy_gap,
    policy_label,
)


def rows_for(policy: str, checkpoint: str = "", tuning: str = "shortest_path") -> list[dict]:
    labels = {"policy": policy, "checkpoint": checkpoint, "tuning": tuning}
    return [
        {**labels, "perception": "gt", "method": "ground_truth", "SR": 90.0, "SR_se": 3.0},
        {**labels, "perception": "seg_rgbd", "method": "latest", "SR": 5.0, "SR_se": 2.0},
        {
            **labels,
            "perception": "seg_rgbd",
            "method": "weighted_averaging",
            "SR": 40.0,
            "SR_se": 5.0,
        },
    ]


def test_policy_labels_name_the_checkpoint_and_a_non_default_tuning():
    assert policy_label(rows_for("frontier")[0]) == "frontier"
    assert policy_label(rows_for("ppo", "ppo_belief", "search")[0]) == "ppo_belief\n(search tuning)"


def test_policy_gap_chart_is_written_from_rows_and_files(tmp_path):
    import json

    rows = (
        rows_for("frontier")
        + rows_for("frontier_verify", tuning="search")
        + rows_for("ppo", "ppo_gt")
    )
    plot_policy_gap(rows, tmp_path / "gap.png", "seg_rgbd")
    assert (tmp_path / "gap.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="no rows with perception 'seg_rgb'"):
        plot_policy_gap(rows, tmp_path / "none.png", "seg_rgb")
    (tmp_path / "rows.json").write_text(json.dumps({"rows": rows}))
    main(
        [str(tmp_path / "rows.json"), "--out", str(tmp_path / "cli.png"), "--policies", "seg_rgbd"]
    )
    assert (tmp_path / "cli.png").is_file()


def test_method_chart_draws_every_method_in_the_paper_order_with_a_reference(tmp_path):
    import json

    rows = rows_for("ppo", "ppo_gt") + [
        {
            "policy": "ppo",
            "checkpoint": "ppo_gt",
            "perception": "seg_rgbd",
            "method": "hits_views",
            "SR": 30.0,
        }
    ]
    assert in_paper_order(r["method"] for r in rows) == [
        "ground_truth",
        "latest",
        "hits_views",
        "weighted_averaging",
    ]
    plot_method_bars(
        rows,
        tmp_path / "methods.png",
        "seg_rgbd",
        reference={"hits_views": 48.3, "latest": 15.8},
        reference_label="paper",
    )
    assert (tmp_path / "methods.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="no rows with perception 'noisy'"):
        plot_method_bars(rows, tmp_path / "none.png", "noisy")
    (tmp_path / "rows.json").write_text(json.dumps({"rows": rows}))
    main([str(tmp_path / "rows.json"), "--out", str(tmp_path / "cli.png"), "--methods", "seg_rgbd"])
    assert (tmp_path / "cli.png").is_file()


def test_perception_gap_chart_is_one_policy_across_perception_models(tmp_path):
    from objnav_env.evaluation.plots import plot_perception_gap

    rows = rows_for("ppo", "ppo_gt") + [{**rows_for("ppo", "ppo_gt")[2], "perception": "noisy"}]
    plot_perception_gap(rows, tmp_path / "gap.png")
    assert (tmp_path / "gap.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="several policies"):
        plot_perception_gap(rows + rows_for("frontier"), tmp_path / "mixed.png")


def test_grouped_bars_draw_only_the_rows_a_group_has():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from objnav_env.evaluation.plots import _grouped_barh

    rows = rows_for("frontier")
    series = [("truth", "0.6"), ("latest", "C0"), ("aggregated", "C1")]
    groups = [("frontier", [(0, rows[0]), (2, rows[2])]), ("frontier_verify", [(2, rows[2])])]
    fig, ax = plt.subplots()
    spans, handles = _grouped_barh(ax, groups, series, "SR")
    plt.close(fig)
    assert len(ax.patches) == 3  # no empty slot for the rows a policy lacks
    assert spans == [(-0.5, 1.5), (2.1, 3.1)]
    assert [h.get_label() for h in handles] == ["truth", "aggregated"]
