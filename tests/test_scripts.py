"""The table scripts under scripts/: what rl_tables.sh would run, and the tables rl_table_md prints."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_rl_tables_others_runs_the_papers_rows_a_config_lacks(tmp_path):
    env = {**os.environ, "DRY_RUN": "1", "METHODS": "others", "PY": sys.executable}
    printed = subprocess.run(
        ["bash", "scripts/rl_tables.sh", "ppo_gt", "frontier_verify"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    from objnav_env.mapping.methods.configs import PAPER_ROWS

    others = [
        s.key for s in PAPER_ROWS if s.key not in ("ground_truth", "latest", "weighted_averaging")
    ]
    assert len(printed) == 2
    for line, name in zip(printed, ("ppo_gt", "frontier_verify")):
        assert f"--methods {','.join(others)} " in line
        assert line.endswith(f"--out results/rl/{name}_seg_rgbd_methods.json")


def test_rl_table_md_finds_the_papers_row_of_every_variant(tmp_path):
    row = {
        "policy": "ppo",
        "checkpoint": "ppo_gt",
        "tuning": "search",
        "params_from": "shortest_path",
        "episodes": 2,
        "SR": 50.0,
        "SR_se": 5.0,
        "FPR": 25.0,
        "FNR": 25.0,
        "FP": 1.0,
        "FN": 0.0,
        "SPL": 40.0,
    }
    rows = [
        {
            **row,
            "perception": "gt",
            "method": "ground_truth",
            "calibrated": False,
            "uncertainty_found": False,
            "SR": 90.0,
        },
        {
            **row,
            "perception": "seg_rgbd",
            "method": "latest",
            "calibrated": False,
            "uncertainty_found": False,
            "SR": 10.0,
        },
        {
            **row,
            "perception": "seg_rgbd",
            "method": "averaging/uncalibrated",
            "calibrated": False,
            "uncertainty_found": True,
        },
    ]
    (tmp_path / "rows.json").write_text(json.dumps({"rows": rows}))
    columns = ["method", "calibrated", "uncertainty_found", "SR", "FPR", "FNR", "FP", "FN", "SPL"]
    paper = {
        "columns": columns,
        "rl_policy": {
            "emsanet": [
                ["averaging", True, True, 60.0, 10.0, 30.0, 1.0, 0.1, 20.0],
                ["averaging", False, True, 32.2, 54.5, 13.3, 3.7, 0.2, 12.0],
            ]
        },
    }
    (tmp_path / "paper.json").write_text(json.dumps(paper))
    printed = subprocess.run(
        [
            sys.executable,
            "scripts/rl_table_md.py",
            str(tmp_path / "rows.json"),
            "--paper",
            str(tmp_path / "paper.json"),
            "--figure",
            str(tmp_path / "methods.png"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    (line,) = [x for x in printed.splitlines() if "averaging/uncalibrated" in x]
    assert "32.2 / 54.5 / 13.3 (emsanet)" in line  # the uncalibrated row, not the calibrated one
    assert (
        "| search (shortest_path values) |" in line and "| 0.50 |" in line
    )  # (50 - 10) / (90 - 10)
    assert (tmp_path / "methods.png").stat().st_size > 10_000


def test_ppo_action_modes_runs_the_shipped_scratch_checkpoint():
    checkpoint = ROOT / "agents/ppo/checkpoints/ppo_scratch.zip"
    command = [
        sys.executable,
        str(ROOT / "studies/ppo_action_modes.py"),
        str(checkpoint),
        "--episodes",
        "1",
        "--max-steps",
        "60",
        "--modes",
        "val_sampled,val_mean_true_direction",
    ]
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = [line for line in done.stdout.splitlines() if line.startswith("| val_")]
    assert [r.split("|")[1].strip() for r in rows] == ["val_sampled", "val_mean_true_direction"]
    assert all(0.0 <= float(r.split("|")[2]) <= 100.0 for r in rows)


def test_compare_records_paired_counts_the_successes_only_one_agent_has(tmp_path, capsys):
    """``--paired``: per method, the episodes only one of two agents succeeds in, with the
    exact sign test of that split (here 1 against 5 of 8 episodes: p = 2 * 7/64)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from compare_records import main, sign_test

    old_wins = [1, 1, 1, 0, 0, 0, 0, 0]
    new_wins = [1, 0, 1, 1, 1, 1, 1, 1]
    for name, wins in (("old", old_wins), ("new", new_wins)):
        records = [{"episode_id": f"val_{i}", "success": float(w)} for i, w in enumerate(wins)]
        row = {"policy": "ppo", "perception": "seg_rgbd", "method": "latest", "SR": 0.0}
        content = {"rows": [row], "episodes": {"ppo/seg_rgbd/latest": records}}
        (tmp_path / f"{name}.json").write_text(json.dumps(content))
    main(["--paired", str(tmp_path / "old.json"), str(tmp_path / "new.json")])
    line = capsys.readouterr().out.splitlines()[1].split()
    assert line[0] == "ppo/seg_rgbd/latest" and line[1:] == ["8", "37.5", "87.5", "1", "5", "0.219"]
    assert sign_test(0, 0) == 1.0 and sign_test(3, 3) == 1.0


def test_cpu_time_counts_the_childrens_cpu_and_keeps_their_exit_status():
    burn = "import time; t = time.process_time(); exec('while time.process_time() - t < 0.6: pass')"
    done = subprocess.run(
        [sys.executable, "scripts/cpu_time.py", "--budget-min", "0.001", "--label", "burn", "--"]
        + [sys.executable, "-c", burn + "; raise SystemExit(3)"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 3
    line = done.stdout.strip().splitlines()[-1]
    assert line.startswith("burn: ") and "exit status 3" in line
    assert "OVER the budget of 0.001 CPU-min" in line  # 0.6 s of CPU is 0.01 min
