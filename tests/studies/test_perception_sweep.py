"""The perception sweep on tiny frames: every snapshot calibrated, a rerun redoes nothing, bad specs
are named."""

from __future__ import annotations

import json

import pytest

from helpers import render_tiny_frames
from studies.perception_sweep import load_spec, run_sweep, snapshot_names

SHIPPED_SPEC = "objnav_env/perception/sweeps/overconfidence.json"


@pytest.fixture(scope="module")
def tiny_frames(tmp_path_factory):
    folder = tmp_path_factory.mktemp("frames")
    render_tiny_frames(folder)
    return folder


def test_a_tiny_sweep_calibrates_every_snapshot_and_resumes(tiny_frames, tmp_path):
    spec = tmp_path / "spec.json"
    common = {
        "model": "seg_rgbd",
        "widths": [4, 8, 8, 8],
        "batch_size": 4,
        "crop": [32, 24],
        "threads": 1,
    }
    spec.write_text(
        json.dumps(
            {
                "frames": str(tiny_frames),
                "variants": [
                    {"name": "compact", "epochs": 2, "snapshots": [1], **common},
                    {
                        "name": "resnet",
                        "architecture": "rgbd_resnet",
                        "epochs": 1,
                        "label_smoothing": 0.1,
                        **common,
                    },
                ],
            }
        )
    )
    out = tmp_path / "sweep"
    # --only trains the named variant; the unfinished other one is left out of the rows
    first = run_sweep(spec, out, threads=1, only=("resnet",))
    assert [(r["variant"], r["epoch"]) for r in first] == [("resnet", 1)]
    assert not (out / "compact.pt").exists()
    with pytest.raises(ValueError, match="unknown variant.*nope.*compact, resnet"):
        run_sweep(spec, out, threads=1, only=("nope",))
    rows = run_sweep(spec, out, threads=1)
    assert [(r["variant"], r["epoch"]) for r in rows] == [
        ("compact", 1),
        ("compact", 2),
        ("resnet", 1),
    ]
    assert (
        rows[2]["architecture"] == "rgbd_resnet" and rows[2]["parameters"] > rows[0]["parameters"]
    )
    for row in rows:
        assert row["temperature"] > 0 and 0 <= row["ece_before"] <= 1 and 0 <= row["ece_after"] <= 1
        assert isinstance(row["paper_regime"], bool)
    assert (out / "compact_e1.pt").is_file() and (out / "reports" / "compact_e1.json").is_file()
    assert json.loads((out / "sweep.json").read_text()) == rows
    assert (
        "| compact | rgbd_segnet |" in (out / "sweep.md").read_text()
        and (out / "ece_vs_miou.png").is_file()
    )
    stamps = {p.name: p.stat().st_mtime_ns for p in out.rglob("*.pt")}
    assert run_sweep(spec, out, threads=1) == rows  # nothing retrained or recalibrated
    assert {p.name: p.stat().st_mtime_ns for p in out.rglob("*.pt")} == stamps


def test_bad_specs_name_the_variant(tmp_path):
    spec = tmp_path / "spec.json"
    for body, match in (
        ({"variants": [{"name": "a", "epochs": 0}]}, "variant 'a'.*epochs"),
        ({"variants": [{"name": "a"}, {"name": "a"}]}, "variant 1 needs a new"),
        ({"variants": [{"name": "a", "architecture": "nope"}]}, "unknown architecture 'nope'"),
        ({"variants": [{"name": "a", "epochs": 3, "snapshots": [4]}]}, "snapshots"),
        ({"frames": "x"}, "needs a 'variants' list"),
    ):
        spec.write_text(json.dumps(body))
        with pytest.raises(ValueError, match=match):
            load_spec(spec)


def test_the_shipped_spec_is_valid():
    frames, variants = load_spec(SHIPPED_SPEC)
    networks = {c.network for c, _ in variants}
    assert len(variants) >= 5 and networks == {"rgbd_segnet", "rgbd_resnet", "rgb_segnet"}
    assert all(snapshot_names(c)[-1] == (c.epochs, c.output_name) for c, _ in variants)


def test_a_finished_variant_ships_as_a_model_with_its_card(tiny_frames, tmp_path):
    from objnav_env.perception.learned import LearnedSegmentation, load_temperature
    from studies.perception_sweep import ship_variant

    spec = tmp_path / "spec.json"
    common = {"widths": [4, 8, 8, 8], "batch_size": 4, "crop": [32, 24], "threads": 1, "epochs": 1}
    spec.write_text(
        json.dumps(
            {
                "frames": str(tiny_frames),
                "variants": [
                    {"name": "small", "model": "seg_rgbd", **common},
                    {"name": "deep", "model": "seg_rgbd", "architecture": "rgbd_resnet", **common},
                ],
            }
        )
    )
    out, weights = tmp_path / "sweep", tmp_path / "weights"
    with pytest.raises(FileNotFoundError, match="has not finished.*--only small"):
        ship_variant(spec, out, "small", "seg_rgbd", weights=weights)
    run_sweep(spec, out, threads=1)
    with pytest.raises(ValueError, match="not registered"):
        ship_variant(spec, out, "small", "seg_rgbd_unknown", weights=weights)
    with pytest.raises(
        ValueError, match="is a rgbd_segnet, but variant 'deep' trains a rgbd_resnet"
    ):
        ship_variant(spec, out, "deep", "seg_rgbd", weights=weights)
    with pytest.raises(ValueError, match="unknown variant 'nope'"):
        ship_variant(spec, out, "nope", "seg_rgbd", weights=weights)

    report = ship_variant(
        spec, out, "small", "seg_rgbd", weights=weights, report_path=tmp_path / "report.json"
    )
    assert load_temperature("seg_rgbd", weights) == pytest.approx(report["temperature"], abs=1e-4)
    sweep_report = json.loads((out / "reports" / "small.json").read_text())
    assert report["temperature"] == pytest.approx(sweep_report["temperature"])  # same model
    LearnedSegmentation("seg_rgbd", folder=weights)  # loads as the registered model
    record = json.loads((weights / "seg_rgbd.train.json").read_text())
    assert record["command"].endswith(f"--out {out} --only small")
    card = (weights / "seg_rgbd.md").read_text()
    assert f"- Training: `{record['command']}`" in card
