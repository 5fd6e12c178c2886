"""A new user's careless runs of the commands: a rerun, a resume of the wrong file, a wrong
name, a bad path. Each ends in one clear line (no traceback) that says what to do, and a
refusal changes no file. ``RUN_CASES`` is counted in docs/reliability.md's table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers import TINY_PPO

#: (case, command, arguments, exit status, what the one line says). In the arguments
#: ``{results}`` is a finished evaluate.py --out, ``{run}`` a finished train.py run folder
#: and ``{tmp}`` an empty folder of the case's own.
RUN_CASES: tuple[tuple[str, str, str, int, str], ...] = (
    (
        "evaluate: the same command again",
        "evaluate",
        "--episodes 1 --max-steps 10 --out {results}",
        2,
        "exists (an earlier run's): pass --resume to continue that run, or --force to overwrite it",
    ),
    (
        "evaluate: --resume with another step limit",
        "evaluate",
        "--episodes 2 --max-steps 20 --out {results} --resume",
        2,
        "differs in env_options.task.max_steps: 10 (this run: 20)",
    ),
    (
        "evaluate: --resume with another policy",
        "evaluate",
        "--policy frontier --episodes 2 --max-steps 10 --resume {results}",
        2,
        "row 'ground_truth' differs in policy: 'shortest_path' (this run: 'frontier')",
    ),
    (
        "evaluate: --resume with another method set",
        "evaluate",
        "--method latest --episodes 2 --max-steps 10 --resume {results}",
        2,
        "the earlier results have methods",
    ),
    (
        "evaluate: --resume with another scoring protocol",
        "evaluate",
        "--sp-until-found --episodes 2 --max-steps 10 --resume {results}",
        2,
        "differs in fingerprint.protocol: '' (this run: 'until_found')",
    ),
    (
        "evaluate: --resume of a file whose episode set changed",
        "evaluate",
        "--episodes 2 --max-steps 10 --resume {tmp}/other_episodes.json",
        2,
        "differs in fingerprint.episodes_file: '0000000000000000' (this run: ",
    ),
    (
        "evaluate: --resume of a cut JSON",
        "evaluate",
        "--episodes 1 --resume {tmp}/truncated.json",
        2,
        "truncated.json is not an evaluate.py results file (JSONDecodeError",
    ),
    (
        "evaluate: --resume of a JSON without episodes",
        "evaluate",
        "--episodes 1 --resume {tmp}/no_episodes.json",
        2,
        "no_episodes.json is not an evaluate.py results file (KeyError",
    ),
    (
        "evaluate: --resume of a JSON that is a list",
        "evaluate",
        "--episodes 1 --resume {tmp}/list.json",
        2,
        "list.json is not an evaluate.py results file",
    ),
    (
        "evaluate: --resume of a missing file",
        "evaluate",
        "--episodes 1 --resume {tmp}/nothere.json",
        2,
        "--resume: no results file",
    ),
    (
        "evaluate: --resume and --force together",
        "evaluate",
        "--episodes 1 --out {results} --resume --force",
        2,
        "--force starts afresh and --resume continues: give one of them",
    ),
    (
        "evaluate: --out is a folder",
        "evaluate",
        "--episodes 1 --out {tmp}",
        2,
        "is a directory: give the results file",
    ),
    (
        "evaluate: a misspelt checkpoint",
        "evaluate",
        "--policy ppo --checkpoint ppo_gtt --episodes 1",
        2,
        "unknown PPO checkpoint 'ppo_gtt' (did you mean 'ppo_gt'?)",
    ),
    (
        "evaluate: a misspelt policy",
        "evaluate",
        "--policy shortest_pth --episodes 1",
        2,
        "shortest_path",
    ),
    (
        "evaluate: a misspelt target category",
        "evaluate",
        "--exclude-targets plants --episodes 1",
        2,
        "unknown target categories ['plants']",
    ),
    (
        "evaluate: --action-decimals for a policy without it",
        "evaluate",
        "--action-decimals 3 --episodes 1",
        2,
        "--policy shortest_path takes no --action-decimals",
    ),
    (
        "train: the same command again",
        "train",
        "--out {run} --no-eval",
        2,
        "holds a run (",
    ),
    (
        "train: --resume with a config the run did not start with",
        "train",
        "--config {tmp}/other.json --out {run} --resume --no-eval",
        2,
        "differs in n_epochs: 1 (--config: 2). Drop --config to resume as the run started",
    ),
    (
        "train: --resume of a corrupt checkpoint",
        "train",
        "--out {run} --resume {tmp}/broken.zip --no-eval",
        2,
        "broken.zip is not a readable checkpoint (BadZipFile: File is not a zip file); resume from an "
        "earlier one, e.g. --resume ",
    ),
    (
        "train: --resume of a missing checkpoint",
        "train",
        "--out {tmp}/new --resume --no-eval",
        2,
        "--resume: no checkpoint",
    ),
    (
        "train: --resume of a finished run",
        "train",
        "--out {run} --resume --no-eval --no-progress",
        0,
        "is finished: ",
    ),
    (
        "train: a missing warm start",
        "train",
        "--out {tmp}/new --init {tmp}/bc0.zip",
        2,
        "bc0.zip (an imitation warm start comes from `python -m objnav_env.pipelines.ppo_imitation pretrain`",
    ),
    (
        "build_dataset: --import of a missing file",
        "build_dataset",
        "--import {tmp}/flat.glb --out {tmp}/data",
        2,
        "--import: no such file(s): ",
    ),
    (
        "build_dataset: --import of a broken scene",
        "build_dataset",
        "--import {tmp}/truncated.json --out {tmp}/data",
        2,
        "--import: ",
    ),
)


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> dict[str, Path]:
    """A finished evaluation (1 episode, 10 steps) and a finished 64-step training run."""
    import evaluate
    from objnav_env.pipelines import train

    folder = tmp_path_factory.mktemp("finished")
    results = folder / "results.json"
    evaluate.main(["--episodes", "1", "--max-steps", "10", "--out", str(results), "--no-progress"])
    config = folder / "tiny.json"
    config.write_text(json.dumps({**TINY_PPO, "total_steps": 64}))
    run = folder / "run"
    train.main(["--config", str(config), "--out", str(run), "--no-eval", "--no-progress"])
    return {"results": results, "run": run, "config": config}


def _case_files(tmp: Path, finished: dict[str, Path]) -> None:
    (tmp / "truncated.json").write_text('{"rows": [')
    (tmp / "no_episodes.json").write_text('{"rows": []}')
    (tmp / "list.json").write_text("[1]")
    (tmp / "broken.zip").write_bytes(b"not a zip")
    other = json.loads(finished["config"].read_text())
    (tmp / "other.json").write_text(json.dumps({**other, "n_epochs": 2}))
    data = json.loads(finished["results"].read_text())
    data["settings"]["fingerprint"]["episodes_file"] = "0" * 16
    (tmp / "other_episodes.json").write_text(json.dumps(data))


def _snapshot(paths: list[Path]) -> dict[str, bytes]:
    files = [p for root in paths for p in ([root] if root.is_file() else root.rglob("*"))]
    return {str(p): p.read_bytes() for p in files if p.is_file()}


@pytest.mark.parametrize(
    ("command", "arguments", "status", "message"),
    [case[1:] for case in RUN_CASES],
    ids=[case[0] for case in RUN_CASES],
)
def test_a_careless_run_ends_in_one_clear_line(
    command, arguments, status, message, finished, tmp_path, capsys
):
    import evaluate
    from objnav_env.pipelines import build_dataset, train

    main = {"evaluate": evaluate.main, "train": train.main, "build_dataset": build_dataset.main}
    _case_files(tmp_path, finished)
    argv = arguments.format(results=finished["results"], run=finished["run"], tmp=tmp_path).split()
    if command == "evaluate":
        argv.append("--no-progress")
    kept = [finished["results"], finished["results"].with_suffix(".episodes.jsonl")]
    before = _snapshot([*kept, finished["run"]])
    if status:
        with pytest.raises(SystemExit) as stopped:
            main[command](argv)
        assert stopped.value.code == status
    else:
        main[command](argv)
    printed = capsys.readouterr()
    text = printed.err if status else printed.out
    assert message in text and "Traceback" not in printed.err
    assert _snapshot([*kept, finished["run"]]) == before  # nothing was replaced
