import json

import pytest

import evaluate
from objnav_env.evaluation import format_table


def test_evaluate_writes_rows_and_prints_table(tmp_path, capsys):
    out = tmp_path / "results.json"
    evaluate.main(
        [
            "--policy",
            "shortest_path",
            "--perception",
            "gt",
            "--split",
            "val",
            "--episodes",
            "3",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    printed = capsys.readouterr().out
    assert "SR" in printed and "shortest_path" in printed
    data = json.loads(out.read_text())
    (row,) = data["rows"]
    assert row["policy"] == "shortest_path" and row["perception"] == "gt" and row["episodes"] == 3
    for key in ("SR", "FPR", "FNR", "SPL", "SoftSPL", "DTG"):
        assert key in row
    assert row["SR"] + row["FPR"] + row["FNR"] == 100.0
    (records,) = data["episodes"].values()
    assert [r["episode_id"] for r in records] == ["val_000_000", "val_000_001", "val_000_002"]


def test_evaluate_is_deterministic(tmp_path):
    rows = []
    for name in ("a.json", "b.json"):
        evaluate.main(["--episodes", "2", "--out", str(tmp_path / name), "--no-progress"])
        content = json.loads((tmp_path / name).read_text())
        assert content.pop("command").endswith(f"--out {tmp_path / name} --no-progress")
        rows.append(content)
    assert rows[0] == rows[1]


def test_evaluate_video(tmp_path):
    evaluate.main(["--episodes", "1", "--video", str(tmp_path / "videos"), "--no-progress"])
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_evaluate_rejects_bad_names(capsys):
    # In this process: the refusal is an argument error, a SystemExit with its one message (any
    # other exception, which would print a traceback, propagates and fails the test).
    with pytest.raises(SystemExit) as exited:
        evaluate.main(["--policy", "oracle", "--episodes", "1"])
    error = capsys.readouterr().err
    assert (
        exited.value.code not in (0, None)
        and "unknown policy 'oracle'; known: frontier, frontier_found, frontier_verify, ppo, ppo_found, shortest_path"
        in error
    )
    assert "Traceback" not in error


def test_format_table_aligns_columns():
    table = format_table([{"policy": "p", "SR": 12.345}], columns=("policy", "SR"))
    assert table.splitlines()[2].split() == ["p", "12.35"]


def test_evaluate_all_methods_writes_the_paper_table_json_csv_and_figures(tmp_path, capsys):
    out = tmp_path / "table.json"
    figures = tmp_path / "figures"
    evaluate.main(
        [
            "--perception",
            "seg_rgb",
            "--methods",
            "all",
            "--episodes",
            "2",
            "--max-steps",
            "60",
            "--out",
            str(out),
            "--figures",
            str(figures),
            "--figure-episodes",
            "1",
            "--no-progress",
        ]
    )
    printed = capsys.readouterr().out
    assert "weighted_averaging/complement" in printed and "uncertainty_found" in printed
    rows = json.loads(out.read_text())["rows"]
    from objnav_env.mapping.methods.configs import PAPER_ROWS, method_name

    assert [r["method"] for r in rows] == [s.key for s in PAPER_ROWS]
    required = {
        "policy",
        "perception",
        "method",
        "calibrated",
        "uncertainty_found",
        "episodes",
        "SR",
        "FPR",
        "FNR",
        "FP",
        "FN",
        "SPL",
    }
    for row in rows:
        assert required <= set(row)
        assert row["SR"] + row["FPR"] + row["FNR"] == 100.0
    assert rows[0]["perception"] == "gt" and rows[1]["perception"] == "seg_rgb"
    assert {method_name(r["method"]) for r in rows} == {s.method for s in PAPER_ROWS}
    csv_lines = out.with_suffix(".csv").read_text().splitlines()
    assert len(csv_lines) == len(rows) + 1 and csv_lines[0].startswith("policy,perception,method")
    assert (figures / "perception_gap.png").stat().st_size > 1000
    assert len(list(figures.glob("map_seg_rgb_episode_*.png"))) == 1


def test_evaluate_all_with_a_detector_keeps_the_label_methods_and_refuses_the_others(tmp_path):
    out = tmp_path / "detector.json"
    evaluate.main(
        [
            "--perception",
            "detector",
            "--methods",
            "all",
            "--episodes",
            "1",
            "--max-steps",
            "30",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert [r["method"] for r in json.loads(out.read_text())["rows"]] == [
        "ground_truth",
        "latest",
        "hits_views",
        "skill_fusion",
    ]
    import pytest

    with pytest.raises(SystemExit, match="need class probabilities"):
        evaluate.main(
            ["--perception", "detector", "--methods", "latest,averaging", "--episodes", "1"]
        )


def test_resume_extends_a_table_to_what_one_run_gives(tmp_path):
    """``--resume`` keeps the earlier records and runs only the later episodes: rows and
    records equal one run of all of them (frontier explorer, noisy perception, two methods)."""
    common = [
        "--policy",
        "frontier",
        "--perception",
        "noisy",
        "--methods",
        "latest,averaging",
        "--max-steps",
        "30",
        "--no-progress",
    ]
    evaluate.main([*common, "--episodes", "2", "--out", str(tmp_path / "first.json")])
    evaluate.main(
        [
            *common,
            "--episodes",
            "3",
            "--resume",
            str(tmp_path / "first.json"),
            "--out",
            str(tmp_path / "resumed.json"),
        ]
    )
    evaluate.main([*common, "--episodes", "3", "--out", str(tmp_path / "once.json")])
    resumed, once = (
        json.loads((tmp_path / name).read_text()) for name in ("resumed.json", "once.json")
    )
    for key in ("rows", "episodes", "settings"):
        assert resumed[key] == once[key], key
    assert resumed["rows"][0]["episodes"] == 3
    assert (
        resumed["command"].startswith("python evaluate.py --policy frontier")
        and "--resume" in resumed["command"]
    )


def test_resume_refuses_results_whose_checkpoint_weights_or_parameters_changed(tmp_path, capsys):
    """Flags alone do not make an evaluation: a results file whose fingerprint (checkpoint
    bytes, perception weights and temperature, tuned parameters, episode file) differs from
    today's files is another evaluation, named field by field."""
    first = tmp_path / "first.json"
    common = ["--perception", "seg_rgbd", "--method", "averaging", "--max-steps", "5"]
    evaluate.main(["--episodes", "1", *common, "--out", str(first), "--no-progress"])
    data = json.loads(first.read_text())
    fingerprint = data["settings"]["fingerprint"]
    assert fingerprint["perception_files"]["seg_rgbd.pt"] and fingerprint["temperature"] > 0
    assert fingerprint["method_params"]["averaging"]  # averaging runs with its tuned τ
    fingerprint["method_params"]["averaging"]["max_uncertainty"] = 0.123
    fingerprint["perception_files"]["seg_rgbd.pt"] = "0" * 16
    first.write_text(json.dumps(data))
    try:
        evaluate.main(["--episodes", "2", *common, "--resume", str(first), "--no-progress"])
    except SystemExit:
        pass
    else:
        raise AssertionError("a results file of other weights and parameters was resumed")
    error = capsys.readouterr().err
    assert "fingerprint.method_params.averaging.max_uncertainty: 0.123 (this run: " in error
    assert "fingerprint.perception_files.seg_rgbd.pt: '0000000000000000' (this run: " in error


def test_a_second_run_never_overwrites_the_first_without_force(tmp_path, capsys):
    """Running the same command again used to overwrite the results and episode log silently."""
    out = tmp_path / "x.json"
    common = ["--episodes", "1", "--max-steps", "10", "--out", str(out), "--no-progress"]
    evaluate.main(common)
    before = out.read_text()
    try:
        evaluate.main(common)
    except SystemExit:
        pass
    else:
        raise AssertionError("the second run overwrote the first")
    assert f"{out} exists (an earlier run's): pass --resume to continue that run, or --force" in (
        capsys.readouterr().err
    )
    assert out.read_text() == before
    out.unlink()  # the episode log alone is guarded too
    try:
        evaluate.main(common)
    except SystemExit:
        pass
    assert "x.episodes.jsonl exists" in capsys.readouterr().err
    evaluate.main([*common, "--force"])
    assert json.loads(out.read_text())["rows"] == json.loads(before)["rows"]


def test_resuming_a_finished_run_runs_nothing_and_keeps_its_file(tmp_path):
    out = tmp_path / "done.json"
    common = ["--episodes", "2", "--max-steps", "20", "--out", str(out), "--no-progress"]
    evaluate.main(common)
    before = json.loads(out.read_text())
    log_lines = (tmp_path / "done.episodes.jsonl").read_text().splitlines()
    evaluate.main([*common, "--resume"])
    after = json.loads(out.read_text())
    assert {k: after[k] for k in ("rows", "episodes", "settings")} == {
        k: before[k] for k in ("rows", "episodes", "settings")
    }
    assert (
        tmp_path / "done.episodes.jsonl"
    ).read_text().splitlines() == log_lines  # no episode ran again


def test_resume_compares_the_default_checkpoint(tmp_path, capsys):
    """An old file (no settings) of ``ppo_belief`` is not resumed by a run without
    ``--checkpoint``, which would use the default ``ppo_gt``."""
    first = tmp_path / "first.json"
    evaluate.main(["--episodes", "1", "--max-steps", "20", "--out", str(first), "--no-progress"])
    content = json.loads(first.read_text())
    content.pop("settings")
    content["rows"][0].update(policy="ppo", checkpoint="ppo_belief")
    first.write_text(json.dumps(content))
    try:
        evaluate.main(
            [
                "--policy",
                "ppo",
                "--episodes",
                "2",
                "--max-steps",
                "20",
                "--resume",
                str(first),
                "--no-progress",
            ]
        )
    except SystemExit:
        pass
    else:
        raise AssertionError("a ppo_belief file was resumed with the default checkpoint")
    assert "checkpoint: 'ppo_belief' (this run: 'ppo_gt')" in capsys.readouterr().err


def test_rows_name_the_profile_their_parameters_come_from(tmp_path):
    out = tmp_path / "search.json"
    evaluate.main(
        [
            "--perception",
            "seg_rgbd",
            "--tuning",
            "search",
            "--methods",
            "latest,hits_views,weighted_averaging",
            "--episodes",
            "1",
            "--max-steps",
            "5",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    rows = {r["method"]: r for r in json.loads(out.read_text())["rows"]}
    assert {m: r["tuning"] for m, r in rows.items()} == dict.fromkeys(rows, "search")
    # hits_views has no search-tuned row, so it runs with (and says) the paper's values.
    assert {m: r["params_from"] for m, r in rows.items()} == {
        "latest": "",
        "hits_views": "shortest_path",
        "weighted_averaging": "search",
    }


def test_the_figures_method_preference_comes_from_the_registry():
    from objnav_env.mapping.methods import METHODS
    from objnav_env.pipelines.evaluate import figure_preference

    preference = figure_preference()
    assert preference[0] == "weighted_averaging" and "ground_truth" not in preference
    uncertain = [METHODS.build(k).rule.has_uncertainty for k in preference]
    assert uncertain == sorted(uncertain, reverse=True)  # maps with uncertainty first


def test_exclude_targets_skips_their_episodes_records_it_and_resumes(tmp_path, capsys):
    from objnav_env.scene.dataset.library import load_split

    episodes = load_split("val").episodes
    # The first val episodes look for sofas: leaving sofas out shows the selection.
    wanted = [e.episode_id for e in episodes if e.target not in ("sofa", "plant")][:4]
    assert wanted != [e.episode_id for e in episodes[:4]]
    out = tmp_path / "no_sofa.json"
    exclude = ["--exclude-targets", "sofa,plant"]
    common = ["--split", "val", *exclude, "--out", str(out), "--no-progress"]
    evaluate.main(["--episodes", "2", *common])
    evaluate.main(["--episodes", "4", *common, "--resume", str(out)])
    data = json.loads(out.read_text())
    (records,) = data["episodes"].values()
    assert [r["episode_id"] for r in records] == wanted
    assert data["settings"]["exclude_targets"] == ["sofa", "plant"]
    capsys.readouterr()
    # Resuming it without the exclusion is another evaluation: refused.
    try:
        evaluate.main(["--episodes", "5", "--out", str(tmp_path / "x.json"), "--resume", str(out)])
    except SystemExit:
        pass
    assert "exclude_targets" in capsys.readouterr().err
    try:
        evaluate.main(["--episodes", "1", "--exclude-targets", "plants", "--no-progress"])
    except SystemExit:
        pass
    assert "unknown target categories ['plants']" in capsys.readouterr().err


def test_resume_refuses_records_of_another_perception_model(tmp_path, capsys):
    first = tmp_path / "seg.json"
    common = ["--method", "latest", "--max-steps", "20", "--no-progress"]
    evaluate.main(["--episodes", "1", "--perception", "noisy", "--out", str(first), *common])
    try:
        evaluate.main(["--episodes", "2", "--perception", "gt", "--resume", str(first), *common])
    except SystemExit:
        pass
    else:
        raise AssertionError("records of another perception model were merged")
    error = capsys.readouterr().err
    assert "is another evaluation" in error and "perception: 'noisy' (this run: 'gt')" in error


def test_an_out_that_is_a_directory_is_refused_before_any_episode(tmp_path, capsys):
    try:
        evaluate.main(["--episodes", "1", "--out", str(tmp_path), "--no-progress"])
    except SystemExit:
        pass
    assert "is a directory" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing ran, nothing written


def test_the_old_method_flags_are_gone(capsys):
    """``--aggregator`` / ``--aggregators`` became ``--method`` / ``--methods`` in 0.1; the old
    names went in 0.2 (CHANGELOG.md)."""
    from objnav_env.pipelines import evaluate

    for flag in ("--aggregators", "--aggregator"):
        with pytest.raises(SystemExit) as exited:
            evaluate.main(["--episodes", "1", flag, "latest"])
        assert exited.value.code == 2 and "unrecognized arguments" in capsys.readouterr().err


def test_a_method_without_probabilities_has_no_calibration_to_show():
    """The calibrated column read "no" for label-only methods and "yes" for others, unsaid why."""
    rows = [
        {"method": "latest", "calibrated": False},
        {"method": "averaging", "calibrated": True},
        {"method": "averaging/uncalibrated", "calibrated": False},
    ]
    lines = format_table(rows, columns=("method", "calibrated")).splitlines()
    assert [line.split()[1] for line in lines[2:5]] == ["–", "yes", "no"]
    assert "reads labels" in lines[5]
    assert len(format_table(rows[1:], columns=("method", "calibrated")).splitlines()) == 4


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        # one flag used to win without a word
        (
            ["--methods", "latest", "--method", "hits_views"],
            "give one method (--method) or several",
        ),
        # used to end in a FileExistsError traceback
        (["--out", "{file}/results.json"], "is a file, not a folder"),
    ],
)
def test_contradictory_or_impossible_flags_are_refused_in_one_line(argv, message, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(SystemExit) as exited:
        evaluate.main([part.format(file=afile) for part in argv] + ["--episodes", "1"])
    error = capsys.readouterr().err
    assert exited.value.code == 2 and message in error and error.count("\n") == 1
