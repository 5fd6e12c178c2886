"""The fidelity findings: exact on the paper's own table, inverted on a reversed one, and the
command on the shipped tables."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from objnav_env.evaluation.findings import fidelity
from objnav_env.evaluation.paper import load_paper_results

ROOT = Path(__file__).resolve().parents[2]
PAPER = load_paper_results()


def rows_like_the_paper(table: str, model: str, sr=lambda sr: sr) -> list[dict]:
    """The paper's rows as our result rows (SR mapped through ``sr``)."""
    rows = []
    for method, calibrated, uncertainty_found, value, *_ in PAPER[table][model]:
        name = method
        if method == "averaging" and not calibrated:
            name = "averaging/uncalibrated"
        elif method == "averaging" and not uncertainty_found:
            name = "averaging/no_uncertainty_found"
        rows.append(
            {
                "method": name,
                "calibrated": calibrated,
                "uncertainty_found": uncertainty_found,
                "SR": sr(value),
                "perception": "gt" if method == "ground_truth" else "seg_rgbd",
            }
        )
    return rows


def test_the_papers_own_table_reproduces_every_finding():
    found = fidelity(rows_like_the_paper("rl_policy", "emsanet"), PAPER, "rl_policy", "emsanet")
    assert found.kendall_tau == pytest.approx(1.0, abs=1e-3)
    assert found.clear_orderings == found.clear_orderings_held > 20
    assert (
        found.gap_closed.ours
        == found.gap_closed.paper
        == pytest.approx((56.4 - 15.8) / (75.0 - 15.8), abs=1e-3)
    )
    assert (
        found.calibration_effect.ours
        == found.calibration_effect.paper
        == pytest.approx(55.6 - 32.2)
    )
    assert found.uncertainty_found_effect.paper == pytest.approx(55.6 - 28.5)
    assert "ground_truth" not in found.methods and len(found.methods) == 10


def test_a_reversed_order_holds_no_clear_ordering_and_missing_rows_give_none():
    reversed_rows = rows_like_the_paper("shortest_path", "emsanet", sr=lambda sr: 100.0 - sr)
    found = fidelity(reversed_rows, PAPER, "shortest_path", "emsanet")
    assert found.kendall_tau == pytest.approx(-1.0, abs=1e-3) and found.clear_orderings_held == 0
    assert found.calibration_effect.ours == pytest.approx(-(73.8 - 47.9))
    partial = [r for r in reversed_rows if r["method"] in ("latest", "hits_views")]
    found = fidelity(partial, PAPER, "shortest_path", "emsanet")
    assert (
        found.kendall_tau is None
        and found.gap_closed.ours is None
        and found.calibration_effect.ours is None
    )
    with pytest.raises(ValueError, match="no 'rl_policy' table for model 'nope'"):
        fidelity(partial, PAPER, "rl_policy", "nope")


def test_a_stand_in_replaces_our_row_of_the_papers_method():
    rows = rows_like_the_paper("shortest_path", "emsanet")
    stubborn = next(r for r in rows if r["method"] == "stubborn")
    rows.append({**stubborn, "method": "stubborn_released/uncalibrated"})
    stubborn["SR"] = 99.0  # our own Stubborn leads; the paper's trails
    own = fidelity(rows, PAPER, "shortest_path", "emsanet")
    assert own.kendall_tau < 0.9 and "stubborn_released/uncalibrated" not in own.methods
    released = fidelity(
        rows, PAPER, "shortest_path", "emsanet", stand_ins={"stubborn": "stubborn_released"}
    )
    assert released.kendall_tau == pytest.approx(1.0, abs=1e-3)
    assert "stubborn_released/uncalibrated" in released.methods
    assert "stubborn" not in released.methods and len(released.methods) == len(own.methods)
    with pytest.raises(
        ValueError, match="seg_rgbd shortest_path rows have no .stubborn_tuned. rows"
    ):
        fidelity(rows, PAPER, "shortest_path", "emsanet", stand_ins={"stubborn": "stubborn_tuned"})


def test_the_command_on_the_shipped_tables(tmp_path):
    shipped = [
        ROOT / "docs/results/shortest_path_seg_rgbd.json",
        ROOT / "docs/results/rl/ppo_gt_seg_rgbd.json",
        ROOT / "docs/results/rl/ppo_gt_seg_rgbd_methods.json",
    ]
    out = tmp_path / "fidelity.json"
    command = [
        sys.executable,
        "-m",
        "objnav_env.pipelines.fidelity",
        *map(str, shipped),
        "--json",
        str(out),
    ]
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    findings = {f["label"]: f for f in json.loads(out.read_text())}
    assert set(findings) == {"shortest_path (arrival protocol)", "ppo (ppo_gt)"}
    ppo = findings["ppo (ppo_gt)"]
    assert len(ppo["methods"]) == 10 and ppo["gap_closed"]["paper"] == pytest.approx(
        0.686, abs=1e-3
    )
    assert "| ppo (ppo_gt) | `seg_rgbd` vs emsanet | 10 |" in done.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "objnav_env.pipelines.fidelity", str(tmp_path / "none.json")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert bad.returncode == 2 and "no such results file" in bad.stderr


def test_the_docs_table_is_the_commands_output_on_every_shipped_table():
    from objnav_env.evaluation.findings import fidelity_markdown
    from objnav_env.pipelines.fidelity import compare

    shipped = sorted((ROOT / "docs/results").glob("shortest_path_*.json")) + sorted(
        (ROOT / "docs/results/rl").glob("*.json")
    )
    table = fidelity_markdown(compare(shipped, None, None, 5.0))
    assert table in (ROOT / "docs/evaluation.md").read_text(), (
        "docs/evaluation.md's fidelity table is stale: paste the output of the command above it"
    )


def test_the_docs_stand_in_table_is_the_commands_output():
    from objnav_env.evaluation.findings import fidelity_markdown
    from objnav_env.pipelines.fidelity import compare

    files = [
        ROOT / f"docs/results/shortest_path_{model}{part}.json"
        for model in ("seg_rgb", "seg_rgbd", "seg_rgbd_fov58")
        for part in ("", "_stubborn")
    ]
    table = fidelity_markdown(compare(files, None, None, 5.0, {"stubborn": "stubborn_released"}))
    assert table in (ROOT / "docs/evaluation.md").read_text(), (
        "docs/evaluation.md's stand-in fidelity table is stale: paste the command's output"
    )
