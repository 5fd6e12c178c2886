"""Tune every method's thresholds per perception model with Optuna's TPE sampler.

Objective (the paper's): success rate of the shortest-path expert on 30 training
episodes, spread over the training scenes, scored by the released arrival protocol
(:class:`~objnav_env.task.scoring.ArrivalScorer`; ``--until-found`` for the env's rule). Trials run in rounds: each round asks every
method's study for ``--batch`` trials and scores all of them along one shared rollout per
episode (every trial is one more method on the same frames), so 20 trials of all
methods cost 20 / batch passes over the episodes. The first 10 trials of each study are
TPE's random start-up; the rest are proposed with the constant-liar strategy.

The best parameters are written (with every trial) to ``results/tuned/<perception>.json``, or
with ``--update-shipped`` to the shipped ``objnav_env/mapping/methods/tuned/<perception>.json``,
where the env and ``evaluate.py`` read them as defaults.

With ``--policy frontier_verify`` (any policy whose path depends on the map) the objective
is that policy's SR on the training episodes instead: the ``search`` tuning profile, written
to ``[results/]tuned/<perception>.search.json`` and used with ``tuning="search"`` (``evaluate.py
--tuning search``). A searching policy sees far more of the apartment than the expert's
short path to the goal, so it meets far more look-alikes; every trial is its own rollout
(the trajectory depends on the map), so it costs ``episodes`` full episodes per trial.

Examples:
    python -m objnav_env.pipelines.tune_methods --perception seg_rgbd --update-shipped
    python -m objnav_env.pipelines.tune_methods --perception seg_rgbd --policy frontier_verify \
        --methods weighted_averaging --trials 8 --episodes 16 --out results/seg_rgbd.search.json
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from objnav_env.agents import POLICIES
from objnav_env.evaluation.jobs import method_env_kwargs
from objnav_env.evaluation.rollout import run_episodes, spread
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.mapping.methods.base import METHODS, search_space_of
from objnav_env.mapping.methods.configs import PAPER_ROWS, MethodConfig
from objnav_env.mapping.methods.tuning import TUNINGS, tuned_path
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.perception import provides_probabilities
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines._plugins import add_plugin_option, import_plugins


def search_space(spec: MethodConfig) -> dict[str, tuple[str, float, float]]:
    """The tunable parameters of one method configuration: the :func:`tunable
    <objnav_env.mapping.methods.base.tunable>` fields of its params dataclass (none:
    nothing to tune)."""
    space = search_space_of(METHODS.get(spec.method).params_type)  # type: ignore[attr-defined]
    if spec.uncertainty_found is False:
        space.pop("max_uncertainty", None)
    return space


def suggest(trial: Any, space: Mapping[str, tuple[str, float, float]]) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for name, (kind, low, high) in space.items():
        if kind == "int":
            params[name] = trial.suggest_int(name, int(low), int(high))
        else:
            params[name] = trial.suggest_float(name, low, high)
    return params


def _studies(specs: Sequence[MethodConfig], storage: str | None, prefix: str) -> dict[str, Any]:
    """One study per configuration, kept in ``storage`` (an Optuna URL, e.g. ``sqlite:///x.db``)
    and loaded from it when it already holds one; trials a killed run left running are failed,
    so that only complete ones count."""
    return {spec.key: open_study(f"{prefix}/{spec.key}", storage, "maximize") for spec in specs}


def open_study(name: str, storage: str | None, direction: str) -> Any:
    """The Optuna study ``name`` in ``storage`` (created, or loaded when it holds one), with the
    trials a killed run left running failed, so that only complete ones count."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        direction=direction, storage=storage, study_name=name, load_if_exists=True
    )
    for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(stale.number, state=TrialState.FAIL)
    return study


def _complete(study: Any) -> list[Any]:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def _ask(study: Any, seed: int, startup: int, constant_liar: bool) -> Any:
    """The next trial, from a TPE sampler seeded by the study's seed and the number of trials
    asked since its last complete one: a resumed study proposes what an uninterrupted one does."""
    import optuna
    from optuna.trial import TrialState

    asked = len(_complete(study)) + len(
        study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    )
    study.sampler = optuna.samplers.TPESampler(
        seed=seed * 10_007 + asked, n_startup_trials=startup, constant_liar=constant_liar
    )
    return study.ask()


def _results(studies: dict[str, Any]) -> dict[str, Any]:
    """``{key: {"params", "SR", "history"}}`` from the studies' complete trials."""
    results = {}
    for key, study in studies.items():
        history = [{"params": t.params, "SR": round(t.value, 2)} for t in _complete(study)]
        results[key] = {
            "params": study.best_params,
            "SR": round(study.best_value, 2),
            "history": history,
        }
    return results


def tune(
    perception: str,
    specs: Sequence[MethodConfig],
    trials: int = 20,
    batch: int = 5,
    episodes: int = 30,
    max_steps: int = 300,
    seed: int = 0,
    progress: bool = True,
    protocol: str = "arrival",
    storage: str | None = None,
) -> dict[str, Any]:
    """Run the searches; returns ``{spec.key: {"params", "SR", "history"}}``.

    Args:
        storage: an Optuna storage URL (``sqlite:///tuning.db``) keeping every trial as it is
            scored; run again after a kill, the search goes on from its complete trials (None:
            in memory).
    """
    studies = _studies(
        specs, storage, f"{perception}/shortest_path/{protocol}/{episodes}x{max_steps}"
    )
    env = shared_env(split="train", perception=perception, task={"max_steps": max_steps})
    policy = POLICIES.build("shortest_path", env=env)
    indices = spread(episodes, len(env.unwrapped.episodes.episodes), offset=0.5)
    rounds = int(np.ceil(trials / batch))
    for round_index in range(rounds):
        pending, rows = [], []
        for number, spec in enumerate(specs):
            study = studies[spec.key]
            size = min(batch, trials - round_index * batch, trials - len(_complete(study)))
            for _ in range(max(size, 0)):
                trial = _ask(study, seed + number, 10, constant_liar=True)
                params = suggest(trial, search_space(spec))
                row = TrackedMethod.build(
                    spec, perception, params, key=f"{spec.key}#{trial.number}"
                )
                pending.append((study, trial, row.key))
                rows.append(row)
        if not rows:
            continue  # a resumed search had scored this round already
        description = f"tune {perception} round {round_index + 1}/{rounds}"
        records = evaluate_shared(
            env, policy, rows, indices, progress, description, protocol=protocol
        )
        for study, trial, row_key in pending:
            study.tell(trial, 100.0 * float(np.mean([r["success"] for r in records[row_key]])))
    env.close()
    return _results(studies)


def tune_for_policy(
    perception: str,
    specs: Sequence[MethodConfig],
    policy: str,
    trials: int = 8,
    episodes: int = 16,
    max_steps: int = 300,
    seed: int = 0,
    progress: bool = True,
    storage: str | None = None,
    policy_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Tune for a policy whose path depends on the map: one rollout per trial and episode;
    returns ``{spec.key: {"params", "SR", "history"}}`` (``storage`` as in :func:`tune`;
    ``policy_kwargs``, e.g. a PPO ``checkpoint``, build the policy)."""
    studies = _studies(specs, storage, f"{perception}/{policy}/{episodes}x{max_steps}")
    for number, spec in enumerate(specs):
        study = studies[spec.key]
        while len(_complete(study)) < trials:
            index = len(_complete(study))
            trial = _ask(study, seed + number, min(10, max(trials // 2, 1)), constant_liar=False)
            params = suggest(trial, search_space(spec))
            kwargs = method_env_kwargs(spec, perception)
            kwargs["method_params"] = {**kwargs.get("method_params", {}), **params}
            own = POLICIES.get(policy).env_options(**dict(policy_kwargs or {}))
            env = gym.make(
                "objnav_env:ObjNav-v0",
                split="train",
                task={"max_steps": max_steps},
                **{**own, **kwargs},
            )
            indices = spread(episodes, len(env.unwrapped.episodes.episodes), offset=0.5)
            description = f"tune {perception} {spec.key} with {policy}, trial {index + 1}/{trials}"
            records = run_episodes(
                env,
                POLICIES.build(policy, env=env, **dict(policy_kwargs or {})),
                indices,
                description,
                progress,
            )
            env.close()
            study.tell(trial, 100.0 * float(np.mean([r["success"] for r in records])))
    return _results(studies)


#: The policy (and checkpoint) each tuning profile is tuned with, when --policy is not given.
TUNED_WITH: dict[str, tuple[str, str | None]] = {
    "shortest_path": ("shortest_path", None),
    "search": ("frontier_verify", None),
    "agent": ("ppo", "ppo_scratch"),
}


def main(argv: list[str] | None = None) -> None:
    import_plugins(argv, "tune_methods")
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    add_plugin_option(parser)
    parser.add_argument("--perception", required=True, help="perception model to tune for")
    parser.add_argument(
        "--methods",
        default="all",
        help="comma-separated method keys (default: every tunable paper row)",
    )
    parser.add_argument("--trials", type=int, default=20, help="trials per method (default 20)")
    parser.add_argument(
        "--batch", type=int, default=5, help="trials per method scored on one rollout (default 5)"
    )
    parser.add_argument(
        "--episodes", type=int, default=30, help="training episodes per trial (default 30)"
    )
    parser.add_argument(
        "--max-steps", type=int, default=300, help="step limit while tuning (default 300)"
    )
    parser.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    parser.add_argument(
        "--policy",
        help="whose success is the objective (default: the --tuning profile's, shortest_path without one; "
        "another policy, e.g. frontier_verify, tunes the search profile: one rollout per trial)",
    )
    parser.add_argument(
        "--checkpoint", help="--policy ppo: the checkpoint whose success is the objective"
    )
    parser.add_argument(
        "--tuning",
        choices=TUNINGS,
        help="the profile written (default shortest_path for the expert, search for another policy; "
        "agent: the PPO agent ppo_scratch, --policy ppo --checkpoint ppo_scratch)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        help=f"output file (default {RESULTS_DIR}/tuned/<perception>.json, "
        "<perception>.search.json for --policy)",
    )
    add_update_shipped(parser, "tuned/<perception>[.search].json")
    parser.add_argument(
        "--until-found",
        action="store_true",
        help="score trials by the env's rule (first found decision) instead of the released arrival protocol",
    )
    parser.add_argument(
        "--storage",
        type=Path,
        help="SQLite file keeping every trial as it is scored (default results/tuned/<output name>.optuna.db): "
        "the same command after a kill goes on from the complete trials",
    )
    parser.add_argument(
        "--fresh", action="store_true", help="start the search afresh (delete the --storage file)"
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.policy is None:
        args.policy, profile_checkpoint = TUNED_WITH[args.tuning or "shortest_path"]
        args.checkpoint = args.checkpoint or profile_checkpoint
    tuning = args.tuning or ("shortest_path" if args.policy == "shortest_path" else "search")
    if (tuning == "shortest_path") != (args.policy == "shortest_path"):
        parser.error(f"--tuning {tuning} is not tuned with --policy {args.policy}")
    shipped = tuned_path(args.perception, tuning=tuning)
    default = RESULTS_DIR / "tuned" / shipped.name
    out = output_path(parser, args.out, args.update_shipped, shipped=shipped, default=default)
    database = args.storage or RESULTS_DIR / "tuned" / f"{out.stem}.optuna.db"
    if args.fresh and database.exists():
        database.unlink()
    database.parent.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{database.resolve()}"
    labels_only = not provides_probabilities(args.perception)
    candidates = (
        PAPER_ROWS
        if args.methods == "all"
        else tuple(MethodConfig.parse(k) for k in args.methods.split(","))
    )
    specs = [
        s for s in candidates if search_space(s) and not (labels_only and s.uses_probabilities)
    ]
    if not specs:
        raise SystemExit(
            f"nothing to tune for {args.perception!r} among {[s.key for s in candidates]}"
        )
    POLICIES.get(args.policy)
    start = time.time()
    expert = args.policy == "shortest_path"
    protocol = ("until_found" if args.until_found else "arrival") if expert else "until_found"
    if expert:
        results = tune(
            args.perception,
            specs,
            args.trials,
            args.batch,
            args.episodes,
            args.max_steps,
            args.seed,
            not args.no_progress,
            protocol,
            storage,
        )
    else:
        results = tune_for_policy(
            args.perception,
            specs,
            args.policy,
            args.trials,
            args.episodes,
            args.max_steps,
            args.seed,
            not args.no_progress,
            storage,
            {"checkpoint": args.checkpoint} if args.checkpoint else None,
        )
    previous = json.loads(out.read_text()).get("rows", {}) if out.is_file() else {}
    document = {
        "perception": args.perception,
        "command": "python -m objnav_env.pipelines.tune_methods "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "objective": f"SR (%) of the {args.policy} policy on {args.episodes} training episodes, max {args.max_steps} steps",
        "policy": args.policy,
        **({"checkpoint": args.checkpoint} if args.checkpoint else {}),
        "protocol": protocol,
        "trials": args.trials,
        "seconds": round(time.time() - start, 1),
        "rows": {**previous, **results},
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.name}.partial")
    partial.write_text(json.dumps(document, indent=1))
    os.replace(partial, out)
    for key, result in results.items():
        print(f"{key:32s} SR {result['SR']:6.2f}  {result['params']}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
