"""Regenerate every table compared with the paper, in one resumable command.

Examples:
    python -m objnav_env.pipelines.paper --ray            # what `make paper` runs; results/paper/
    python -m objnav_env.pipelines.paper --ray auto       # on a running Ray cluster
    python -m objnav_env.pipelines.paper --update-shipped # replace docs/results/ (a checkout only)
    python -m objnav_env.pipelines.paper --models seg_rgbd --sp-episodes 20 --rl-episodes 10

It runs, as ``evaluate.py`` would:

1. the shortest-path tables of the stand-in models (``--models``; the released arrival
   protocol, every method each model can drive, ``--sp-episodes`` val episodes each);
2. for each of them with a shipped released-Stubborn classifier (``seg_rgb``, ``seg_rgbd``,
   ``seg_rgbd_fov58``), Stubborn both ways on the same episodes (``make stubborn-released``'s
   table without the fit; ``--no-released-stubborn`` leaves them out);
3. the RL table of the shipped agent (``--checkpoint``, default ``ppo_scratch``) with
   ``--rl-perception`` (default ``seg_rgbd``): every paper row, ``--rl-episodes`` episodes
   of at most ``--rl-max-steps`` steps each;

then writes the fidelity report (``paper_fidelity.md`` and ``.json``: Kendall τ, orderings,
gap closed, effects), the same for the shortest-path tables with the released Stubborn
standing in for the paper's (``paper_fidelity_stubborn_released.md`` and ``.json``, as
``fidelity --stand-in stubborn=stubborn_released``), the perception-gap chart of each table
and the failure breakdown of the RL table (``figures/``). One progress bar with an ETA covers the whole run (each rollout
weighted by the time its kind takes: :class:`RunProgress`).

A killed run goes on where it stopped when the same command runs again: each evaluation keeps
its episode log and resumes from it, refusing files of another evaluation. ``--force``
starts every evaluation afresh.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from objnav_env.evaluation.episode_log import log_path, logged_episodes
from objnav_env.evaluation.failures import failure_breakdown
from objnav_env.evaluation.jobs import supported_specs
from objnav_env.mapping.methods.configs import PAPER_ROWS
from objnav_env.mapping.methods.stubborn import StubbornReleasedRule
from objnav_env.perception import PERCEPTIONS, provides_probabilities
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser

#: The stand-in models of the paper's shortest-path tables (``make tables``' MODELS).
SP_MODELS = (
    "standin_emsanet",
    "standin_segformer",
    "noisy",
    "seg_rgb",
    "seg_rgbd",
    "detector",
    "seg_rgbd_indomain",
    "seg_rgbd_fov58",
)

#: The methods of a released-Stubborn table (``make stubborn-released``'s): ours beside the
#: released code's fit, so that the file stands on its own.
STUBBORN_METHODS = "stubborn/uncalibrated,stubborn_released/uncalibrated"

#: The fidelity report's stand-in for the released-Stubborn report.
STUBBORN_STAND_IN = "stubborn=stubborn_released"

#: The time of one RL rollout of at most 500 steps, in shortest-path rollouts (the ETA's
#: weight of each rollout; measured with --ray on 2 cores: 0.25-0.33 s per shortest-path
#: rollout and 0.72 s per RL rollout at stops 51 and 52).
RL_ROLLOUT_COST = 2.5

#: Where ``--update-shipped`` writes: the checkout's shipped results.
SHIPPED_DIR = Path(__file__).resolve().parents[2] / "docs" / "results"


@dataclass(frozen=True)
class Stage:
    """One evaluation of the run.

    Attributes:
        name: the results file's stem.
        arguments: its ``evaluate.py`` arguments, without ``--out``, ``--resume`` and ``--ray``.
        rollouts: rollouts it runs: episodes × (1 for the expert's shared rollout, else one per
            method).
        folder: its folder under the output root ("" or "rl").
        stand_in: a released-Stubborn table (its report is the stand-in one; no chart).
        cost: the time of one of its rollouts, in shortest-path rollouts (for the ETA only).
    """

    name: str
    arguments: tuple[str, ...]
    rollouts: int
    folder: str = ""
    stand_in: bool = False
    cost: float = 1.0


def plan(args: argparse.Namespace) -> list[Stage]:
    """The evaluations ``args`` ask for: shortest-path tables, released-Stubborn tables, RL."""
    episodes = ("--split", "val", "--episodes", str(args.sp_episodes))

    def shortest_path(model: str, methods: str) -> tuple[str, ...]:
        return ("--policy", "shortest_path", "--perception", model, "--methods", methods, *episodes)

    stages = [
        Stage(f"shortest_path_{model}", shortest_path(model, "all"), args.sp_episodes)
        for model in args.models
    ]
    if args.released_stubborn:
        stages += [
            Stage(
                f"shortest_path_{model}_stubborn",
                shortest_path(model, STUBBORN_METHODS),
                args.sp_episodes,
                stand_in=True,
            )
            for model in args.models
            if StubbornReleasedRule.classifier_file(model).is_file()
        ]
    methods = supported_specs(PAPER_ROWS, provides_probabilities(args.rl_perception))
    stages.append(
        Stage(
            f"{args.checkpoint}_{args.rl_perception}_all",
            ("--policy", "ppo", "--checkpoint", args.checkpoint, "--methods", "all")
            + ("--perception", args.rl_perception, "--split", "val")
            + ("--episodes", str(args.rl_episodes), "--max-steps", str(args.rl_max_steps)),
            args.rl_episodes * len(methods),
            "rl",
            cost=RL_ROLLOUT_COST * min(args.rl_max_steps, 500) / 500,
        )
    )
    return stages


def rollouts_done(stage: Stage, results: Path) -> int:
    """How many of ``stage``'s rollouts its results file or episode log already holds."""
    return stage.rollouts if results.is_file() else logged_episodes(log_path(results))


class RunProgress:
    """One progress bar over the whole run. It advances by each rollout's :attr:`Stage.cost`,
    so that its ETA holds across stages whose rollouts take different times (an RL rollout
    takes about 2.5 shortest-path ones); the postfix counts the rollouts themselves.

    Args:
        stages: the run's evaluations.
        done: rollouts each of them has already finished (a resumed run).
        disable: show nothing.
    """

    def __init__(self, stages: Sequence[Stage], done: Sequence[int], disable: bool = False) -> None:
        self.rollouts = sum(done)
        self.total = sum(stage.rollouts for stage in stages)
        self.stage = stages[0]
        self.bar = tqdm(
            total=sum(stage.rollouts * stage.cost for stage in stages),
            initial=sum(n * stage.cost for n, stage in zip(done, stages)),
            desc="paper",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}{postfix}",
            postfix=f"{self.rollouts}/{self.total} rollouts",
            disable=disable,
            file=sys.stderr,
        )

    def start(self, stage: Stage) -> None:
        """``stage`` runs next."""
        self.stage = stage
        self._show()

    def episode(self) -> None:
        """One rollout of the current stage finished."""
        self.rollouts += 1
        self._show(refresh=False)
        self.bar.update(self.stage.cost)

    def _show(self, refresh: bool = True) -> None:
        self.bar.set_postfix_str(
            f"{self.rollouts}/{self.total} rollouts, {self.stage.name}", refresh=refresh
        )

    def close(self) -> None:
        self.bar.close()


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help=f"output folder (default {RESULTS_DIR / 'paper'})")
    add_update_shipped(parser, "docs/results/ tables, figures and fidelity report")
    parser.add_argument(
        "--models",
        type=lambda text: tuple(m.strip() for m in text.split(",") if m.strip()),
        default=SP_MODELS,
        help=f"comma-separated perception models of the shortest-path tables (default {','.join(SP_MODELS)})",
    )
    parser.add_argument(
        "--sp-episodes", type=int, default=300, help="val episodes per SP table (300)"
    )
    parser.add_argument(
        "--no-released-stubborn",
        dest="released_stubborn",
        action="store_false",
        help="leave out the released-Stubborn tables and their fidelity report",
    )
    parser.add_argument("--checkpoint", default="ppo_scratch", help="the RL table's PPO agent")
    parser.add_argument("--rl-perception", default="seg_rgbd", help="the RL table's perception")
    parser.add_argument(
        "--rl-episodes", type=int, default=200, help="val episodes per RL row (200)"
    )
    parser.add_argument(
        "--rl-max-steps", type=int, default=500, help="the RL episodes' step limit (500)"
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="",
        metavar="ADDRESS",
        help="run the episodes as Ray tasks: on a new local Ray (every core) without ADDRESS, else on the "
        "cluster at ADDRESS",
    )
    parser.add_argument(
        "--force", action="store_true", help="start every evaluation afresh (no resume)"
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return parser


def main(argv: list[str] | None = None) -> None:
    from objnav_env.pipelines import evaluate

    parser = build_parser()
    args = parser.parse_args(argv)
    for name in ("sp_episodes", "rl_episodes", "rl_max_steps"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    unknown = [m for m in (*args.models, args.rl_perception) if m not in PERCEPTIONS.names()]
    if unknown:
        parser.error(
            f"unknown perception model(s) {unknown}; known: {', '.join(PERCEPTIONS.names())}"
        )
    root = output_path(parser, args.out, args.update_shipped, SHIPPED_DIR, RESULTS_DIR / "paper")
    if args.update_shipped and not SHIPPED_DIR.is_dir():
        parser.error(f"--update-shipped writes {SHIPPED_DIR}, which only a checkout has")
    stages = plan(args)
    paths = [root / stage.folder / f"{stage.name}.json" for stage in stages]
    for path in paths:
        path.parent.mkdir(parents=True, exist_ok=True)
    done = [0 if args.force else rollouts_done(s, p) for s, p in zip(stages, paths)]
    progress = RunProgress(stages, done, disable=args.no_progress)
    try:
        for stage, path in zip(stages, paths):
            progress.start(stage)
            again = not args.force and (path.is_file() or log_path(path).is_file())
            argv_stage = [*stage.arguments, "--out", str(path), "--no-progress"]
            argv_stage.append("--resume" if again else "--force")
            if args.ray is not None:
                argv_stage += ["--ray", *([args.ray] if args.ray else [])]
            with path.with_suffix(".txt").open("w") as printed, contextlib.redirect_stdout(printed):
                evaluate.main(argv_stage, on_episode=progress.episode)
    except SystemExit as stop:
        progress.close()
        if stop.code in (130, 143):
            again = " ".join(sys.argv[1:] if argv is None else argv)
            print(
                f"objnav-paper: stopped; the finished episodes are kept. Go on with: "
                f"python -m objnav_env.pipelines.paper {again}",
                file=sys.stderr,
            )
        raise
    progress.close()
    _report(root, stages, paths)


def _report(root: Path, stages: list[Stage], paths: list[Path]) -> None:
    """The fidelity reports and the figures of the finished tables (a released-Stubborn
    table has no chart of its own: it is two rows of the model's table)."""
    from objnav_env.evaluation.plots import plot_failures, plot_perception_gap
    from objnav_env.evaluation.tables import read_records

    figures = root / "figures"
    figures.mkdir(exist_ok=True)
    for stage, path in zip(stages, paths):
        if stage.stand_in:
            continue
        records, rows, _ = read_records(path)
        if any(row["perception"] != "gt" for row in rows):
            plot_perception_gap(rows, figures / f"perception_gap_{stage.name}.png")
        if stage.folder == "rl":
            plot_failures(
                {method: failure_breakdown(value) for method, value in records.items()},
                figures / f"failures_{stage.name}.png",
                f"{stage.name}: why episodes fail",
            )
    tables = [path for stage, path in zip(stages, paths) if not stage.stand_in]
    reports = [_fidelity_report(root / "paper_fidelity", tables)]
    released = {stage.name.removesuffix("_stubborn") for stage in stages if stage.stand_in}
    if released:
        stand_in_tables = [
            path for stage, path in zip(stages, paths) if stage.stand_in or stage.name in released
        ]
        reports.append(
            _fidelity_report(
                root / "paper_fidelity_stubborn_released",
                stand_in_tables,
                ["--stand-in", STUBBORN_STAND_IN],
            )
        )
    print(f"wrote {len(paths)} tables, {', '.join(map(str, reports))} and {figures}")


def _fidelity_report(stem: Path, tables: list[Path], options: Sequence[str] = ()) -> Path:
    """The fidelity command over ``tables`` (with ``options``), written to ``stem``.md and
    .json; returns the markdown file."""
    from objnav_env.pipelines import fidelity

    with contextlib.redirect_stdout(sys.stderr):
        fidelity.main(
            [
                *map(str, tables),
                *options,
                "--markdown",
                str(stem.with_suffix(".md")),
                "--json",
                str(stem.with_suffix(".json")),
            ]
        )
    return stem.with_suffix(".md")


if __name__ == "__main__":
    main()
