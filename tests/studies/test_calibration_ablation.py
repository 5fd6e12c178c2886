"""The fixed-threshold calibration ablation on one episode."""

from __future__ import annotations

import json

import pytest

from studies.calibration_ablation import main


def test_ablation_writes_one_row_per_threshold_and_calibration(tmp_path, capsys):
    out = tmp_path / "ablation.json"
    main(
        [
            "--perception",
            "seg_rgb",
            "--thresholds",
            "0.4,0.9",
            "--episodes",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    data = json.loads(out.read_text())
    assert set(data["rows"]) == {
        "averaging/cal@0.4",
        "averaging/uncal@0.4",
        "averaging/cal@0.9",
        "averaging/uncal@0.9",
    }
    assert all(row["episodes"] == 1 and 0 <= row["SR"] <= 100 for row in data["rows"].values())
    assert "calibration_ablation --perception seg_rgb" in data["command"]
    with pytest.raises(SystemExit):
        main(["--perception", "seg_rgb", "--thresholds", "1.5", "--out", str(out)])
