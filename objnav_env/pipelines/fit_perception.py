"""Fit a stand-in perception model to a network's published shortest-path table.

Example:
    objnav-fit perception --network emsanet --trials 60 --update-shipped

The model is :class:`~objnav_env.perception.standin.StandinPerception` (the ``noisy`` model's
coherent errors with a network's overconfidence); its fitted fields are those with a search
range in :class:`~objnav_env.perception.standin.StandinConfig`. Optuna's TPE proposes them
(seeded; every trial is kept in an SQLite file, so the same command after a kill goes on from
the complete trials). Each trial:

1. **calibrates** the proposed model as ``calibrate_perception`` calibrates a network: the
   temperature T by NLL on 1,500 sampled pixels per frame of the even calibration frames,
   ECE and uECE before and after on the odd ones (frames along the expert's paths in training
   apartments, :data:`CALIBRATION_EPISODES` episodes). T becomes the model's ``temperature``;
2. **tunes and scores** the paper's rows in one shared shortest-path rollout per episode
   (the released arrival protocol) over two disjoint sets of training episodes: every
   tunable row runs with :data:`CANDIDATES` threshold sets (its defaults and seeded uniform
   draws from its search space, the same in every trial), the set with the best SR on the
   *selection* episodes is kept (the paper tunes each method for SR), and the row's metrics
   are read on the *scoring* episodes.

The objective (minimised; documented in ``docs/perception.md``) is

    mean |SR - SR*| + 0.5 mean |FPR - FPR*| + 10 (1 - tau) + calibration,

over the paper's rows (``*``) without ground truth and Stubborn (its classifier is fitted
for the model after the fit), tau the Kendall tau of the rows' SR order, and ``calibration``
``0.5 (|ECE_before - 26| + |ECE_after - 5|) + 10 max(0, 2.5 - T)`` for EMSANet (its
published figures, in points) and ``0.5 (|ECE gain - 1| + |uECE gain - 10|)`` for SegFormer
(the paper gives only the gains).

How the fit and the tuning alternate: inside the fit, thresholds are re-chosen for every
proposed model (step 2's random search); after it, the fitted model's thresholds are tuned
as every shipped model's are (``objnav-tune-methods --perception standin_<network>``: TPE,
20 trials, the shortest-path expert on 30 training episodes) and Stubborn's classifier is
fitted (``objnav-fit stubborn``), and the table is measured on the 300 val episodes. Every
episode the fit sees is a training episode: none is in the val split that the shortest-path
and RL tables use.

The fit record (``standin_<network>.json``: the fitted parameters, T, ECE, and each row
against the paper's) and its card (``.md``) are written to ``--out`` (default
``results/fit_perception/``), or with ``--update-shipped`` beside the learned models'
weights, where ``standin_<network>`` reads them.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import kendalltau
from tqdm import tqdm

from objnav_env.agents import POLICIES
from objnav_env.core.frame import Frame
from objnav_env.core.metrics import summarize
from objnav_env.core.validation import check_int
from objnav_env.evaluation.paper import PaperKey, load_paper_results, paper_key, paper_rows
from objnav_env.evaluation.rollout import rollout, spread
from objnav_env.evaluation.shared import evaluate_shared, shared_env
from objnav_env.mapping.methods.configs import PAPER_ROWS, MethodConfig
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.perception.calibration import ece, fit_temperature, uece
from objnav_env.perception.standin import (
    NETWORKS,
    STANDIN_DIR,
    StandinConfig,
    StandinPerception,
    fit_path,
    search_space,
)
from objnav_env.pipelines._outputs import RESULTS_DIR, add_update_shipped, output_path
from objnav_env.pipelines._parser import CommandParser
from objnav_env.pipelines.tune_methods import search_space as method_search_space
from objnav_env.scene.dataset.library import load_split

#: Threshold sets each tunable row runs with in every trial (its defaults and seeded draws).
CANDIDATES = 8

#: Training episodes whose expert frames calibrate each proposed model.
CALIBRATION_EPISODES = 6

#: Labelled pixels sampled per calibration frame (as ``calibrate_perception``).
PIXELS_PER_FRAME = 1500

#: The paper's rows the objective compares (ground truth is no method; Stubborn's classifier is
#: fitted after the fit, for the fitted model).
FIT_ROWS: tuple[MethodConfig, ...] = tuple(
    spec
    for spec in PAPER_ROWS
    if spec.method not in ("ground_truth", "stubborn")
    and spec.key != "weighted_averaging/complement"
)


#: The smallest value of each :class:`FitBudget` field.
_BUDGET_LOWEST = {
    "trials": 1,
    "startup": 0,
    "select_episodes": 1,
    "score_episodes": 1,
    "calibration_episodes": 1,
    "candidates": 1,
    "max_steps": 10,
}

#: The ``--help`` line of each :class:`FitBudget` field's flag.
_BUDGET_HELP = {
    "trials": "TPE trials",
    "startup": "random start-up trials",
    "select_episodes": "training episodes that choose thresholds",
    "score_episodes": "training episodes that score rows",
    "calibration_episodes": "training episodes whose frames calibrate",
    "candidates": "threshold sets per tunable row",
    "max_steps": "step limit per episode",
}


@dataclass(frozen=True)
class FitBudget:
    """How much a fit evaluates.

    Attributes:
        trials: TPE trials (proposed models), the first ``startup`` of them random.
        startup: TPE's random start-up trials.
        select_episodes: training episodes on which each row's thresholds are chosen.
        score_episodes: training episodes (disjoint from those) on which rows are scored.
        calibration_episodes: training episodes whose expert frames calibrate each model.
        candidates: threshold sets per tunable row.
        max_steps: step limit of each episode.
    """

    trials: int = 50
    startup: int = 12
    select_episodes: int = 20
    score_episodes: int = 30
    calibration_episodes: int = CALIBRATION_EPISODES
    candidates: int = CANDIDATES
    max_steps: int = 300

    def __post_init__(self) -> None:
        for item in fields(self):
            check_int(f"FitBudget.{item.name}", getattr(self, item.name), _BUDGET_LOWEST[item.name])

    @property
    def name(self) -> str:
        """What the study's name records of the budget (a changed budget is another study)."""
        return (
            f"{self.select_episodes}+{self.score_episodes}x{self.max_steps}"
            f"/c{self.candidates}/cal{self.calibration_episodes}"
        )


@dataclass(frozen=True)
class Target:
    """What a fit aims at: a network's published shortest-path rows and calibration figures.

    Attributes:
        network: the paper's network (``emsanet``, ``segformer``).
        rows: ``{paper key: {"SR", "FPR", ...}}`` of the rows the objective compares.
        calibration: the paper's calibration figures of the network, in points.
    """

    network: str
    rows: Mapping[PaperKey, Mapping[str, float]]
    calibration: Mapping[str, float]

    @classmethod
    def from_paper(cls, network: str, paper: Mapping[str, Any] | None = None) -> Target:
        """The published target of ``network``."""
        if network not in NETWORKS:
            raise ValueError(f"unknown network {network!r}; known: {', '.join(NETWORKS)}")
        paper = dict(paper or load_paper_results())
        theirs = paper_rows(paper, "shortest_path", network)
        keys = {_key(spec) for spec in FIT_ROWS}
        return cls(
            network,
            {key: row for key, row in theirs.items() if key in keys},
            dict(paper["calibration"][network]),
        )


def _key(spec: MethodConfig) -> PaperKey:
    key = paper_key(
        {
            "method": spec.key,
            "calibrated": spec.calibrated,
            "uncertainty_found": spec.uncertainty_found,
        }
    )
    assert key is not None
    return key


# ----------------------------------------------------------------------------- calibration
def collect_frames(episodes: Sequence[int], max_steps: int = 300, stride: int = 3) -> list[Frame]:
    """Every ``stride``-th frame along the shortest-path expert's paths of training ``episodes``."""
    env = shared_env(split="train", perception="gt", task={"max_steps": max_steps})
    policy = POLICIES.build("shortest_path", env=env)
    frames = []
    for index in episodes:
        for step, _ in enumerate(rollout(env, policy, index)):
            if step % stride == 0:
                frames.append(env.unwrapped.last_frame)
    env.close()
    return frames


def calibration_of(
    config: StandinConfig, frames: Sequence[Frame], seed: int = 0
) -> dict[str, float]:
    """The model's temperature, fitted by NLL on the even frames, and its ECE / uECE before and
    after scaling and pixel accuracy on the odd ones (fractions), as ``calibrate_perception``
    measures a network."""
    model = StandinPerception(config)
    model.reset(np.random.default_rng(seed))
    pick = np.random.default_rng(seed + 1)
    sets: list[tuple[list[np.ndarray], list[np.ndarray]]] = [([], []), ([], [])]
    for number, frame in enumerate(frames):
        output = model(frame)
        valid = np.flatnonzero(np.asarray(frame.depth).ravel() > 0)
        if not len(valid):
            continue
        chosen = pick.choice(valid, size=min(PIXELS_PER_FRAME, len(valid)), replace=False)
        logits, labels = sets[number % 2]
        logits.append(output.logits.reshape(output.logits.shape[0], -1)[:, chosen].T)
        labels.append(np.asarray(frame.semantic).ravel()[chosen].astype(np.int64))
    if not sets[1][0]:
        raise ValueError("calibration needs at least two frames with valid depth")
    (fit_logits, fit_labels), (test_logits, test_labels) = (
        (np.concatenate(logits), np.concatenate(labels)) for logits, labels in sets
    )
    temperature = float(fit_temperature(fit_logits, fit_labels))
    return {
        "temperature": temperature,
        "ece_before": ece(test_logits, test_labels),
        "ece_after": ece(test_logits, test_labels, temperature),
        "uece_before": uece(test_logits, test_labels),
        "uece_after": uece(test_logits, test_labels, temperature),
        "accuracy": float(np.mean(test_logits.argmax(axis=1) == test_labels)),
    }


# ----------------------------------------------------------------------------- the table
def threshold_candidates(spec: MethodConfig, count: int, seed: int = 0) -> list[dict[str, Any]]:
    """``count`` threshold sets of a row: ``{}`` (its defaults) and seeded uniform draws from its
    search space (one set only for a row with nothing to tune)."""
    space = method_search_space(spec)
    if not space:
        return [{}]
    rng = np.random.default_rng([seed, sum(map(ord, spec.key))])
    sets: list[dict[str, Any]] = [{}]
    for _ in range(count - 1):
        draw: dict[str, Any] = {}
        for name, (kind, low, high) in space.items():
            draw[name] = (
                int(rng.integers(int(low), int(high) + 1))
                if kind == "int"
                else float(rng.uniform(low, high))
            )
        sets.append(draw)
    return sets


def episode_sets(budget: FitBudget, total: int) -> tuple[list[int], list[int], list[int]]:
    """Disjoint training episode indices: (selection, scoring, calibration)."""
    need = budget.select_episodes + budget.score_episodes + budget.calibration_episodes
    if need > total:
        raise ValueError(f"the fit needs {need} training episodes, the split has {total}")
    everything = spread(need, total, offset=0.5)
    return (
        everything[: budget.select_episodes],
        everything[budget.select_episodes : budget.select_episodes + budget.score_episodes],
        everything[budget.select_episodes + budget.score_episodes :],
    )


def measure_table(
    config: StandinConfig,
    select: Sequence[int],
    score: Sequence[int],
    candidates: int = CANDIDATES,
    max_steps: int = 300,
    seed: int = 0,
    progress: bool = False,
) -> list[dict[str, Any]]:
    """The :data:`FIT_ROWS` of the stand-in ``config`` (module docstring, step 2): one result row
    per method configuration (``method``, switches, ``SR``, ``FPR``, ``FNR``, ``FP``, ``FN``,
    ``params``: the thresholds chosen on ``select``), metrics on ``score``."""
    env = shared_env(
        split="train",
        perception="standin",
        perception_params=config.to_dict(),
        task={"max_steps": max_steps},
    )
    policy = POLICIES.build("shortest_path", env=env)
    rows, owners = [], []
    for spec in FIT_ROWS:
        for number, params in enumerate(threshold_candidates(spec, candidates, seed)):
            rows.append(TrackedMethod.build(spec, "standin", params, key=f"{spec.key}#{number}"))
            owners.append((spec, params))
    episodes = [*select, *score]
    records = evaluate_shared(
        env, policy, rows, episodes, progress, "fit table", protocol="arrival"
    )
    env.close()
    chosen: dict[str, tuple[float, dict[str, Any], list[dict[str, Any]]]] = {}
    for row, (spec, params) in zip(rows, owners):
        on_select = float(np.mean([r["success"] for r in records[row.key][: len(select)]]))
        if spec.key not in chosen or on_select > chosen[spec.key][0]:
            chosen[spec.key] = (on_select, params, records[row.key][len(select) :])
    table = []
    for spec in FIT_ROWS:
        _, params, scored = chosen[spec.key]
        table.append(
            {
                "method": spec.key,
                "calibrated": spec.calibrated,
                "uncertainty_found": bool(spec.uncertainty_found),
                **summarize(scored),
                "params": params,
            }
        )
    return table


# ----------------------------------------------------------------------------- objective
def objective(
    table: Sequence[Mapping[str, Any]], calibration: Mapping[str, float], target: Target
) -> tuple[float, dict[str, float]]:
    """The fit's objective (module docstring) and its parts."""
    ours = {paper_key(dict(row)): row for row in table}
    keys = [key for key in target.rows if key in ours]
    if len(keys) < 3:
        raise ValueError(f"need at least 3 of the target's rows, got {keys}")
    sr = np.array([ours[k]["SR"] for k in keys])
    sr_paper = np.array([target.rows[k]["SR"] for k in keys])
    fpr = np.array([ours[k]["FPR"] for k in keys])
    fpr_paper = np.array([target.rows[k]["FPR"] for k in keys])
    tau = float(kendalltau(sr, sr_paper)[0])
    tau = 0.0 if not np.isfinite(tau) else tau
    parts = {
        "sr": float(np.mean(np.abs(sr - sr_paper))),
        "fpr": 0.5 * float(np.mean(np.abs(fpr - fpr_paper))),
        "rank": 10.0 * (1.0 - tau),
        "calibration": calibration_penalty(calibration, target.calibration),
    }
    return float(sum(parts.values())), {**parts, "tau": tau}


def calibration_penalty(measured: Mapping[str, float], published: Mapping[str, float]) -> float:
    """How far the model's calibration is from the paper's figures, in points (see module)."""
    before, after = 100 * measured["ece_before"], 100 * measured["ece_after"]
    if "ece_before" in published:
        penalty = 0.5 * (
            abs(before - published["ece_before"]) + abs(after - published["ece_after"])
        )
        return penalty + 10.0 * max(0.0, 2.5 - measured["temperature"])
    gain = before - after
    uece_gain = 100 * (measured["uece_before"] - measured["uece_after"])
    return 0.5 * (
        abs(gain - published.get("ece_improvement_points", 0.0))
        + abs(uece_gain - published.get("uece_improvement_points", 0.0))
    )


# ----------------------------------------------------------------------------- the search
def _suggest(trial: Any) -> StandinConfig:
    params = {}
    for name, (low, high, log) in search_space().items():
        params[name] = trial.suggest_float(name, low, high, log=log)
    return StandinConfig(**params)


def fit(
    network: str,
    budget: FitBudget = FitBudget(),
    seed: int = 0,
    storage: str | None = None,
    progress: bool = True,
    start: StandinConfig | None = None,
    target: Target | None = None,
) -> dict[str, Any]:
    """Run (or resume) the fit; returns the fit record (the best trial, re-measured).

    Args:
        network: the paper's network whose table is the target.
        budget: what each trial evaluates, and how many trials.
        seed: the TPE sampler's and the threshold draws' seed.
        storage: an Optuna URL (``sqlite:///fit.db``) keeping the trials (None: in memory).
        start: parameters to try first: the first trial of a new study (default:
            :class:`StandinConfig`'s defaults), or, given for a study that has trials, the next
            one unless a trial had them already (a warm start from an earlier fit).
        target: the table to fit (default: the paper's for ``network``).
    """
    from optuna.trial import TrialState

    from objnav_env.pipelines.tune_methods import _ask, open_study

    target = target or Target.from_paper(network)
    study = open_study(f"standin/{network}/{budget.name}/seed{seed}", storage, "minimize")
    total = len(load_split("train").episodes)
    select, score, calibration_set = episode_sets(budget, total)
    frames = collect_frames(calibration_set, budget.max_steps)
    start_params = {name: getattr(start or StandinConfig(), name) for name in search_space()}
    tried = [trial.params for trial in study.get_trials(deepcopy=False)]
    if not study.trials or (start is not None and start_params not in tried):
        study.enqueue_trial(start_params)
    done = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
    bar = tqdm(
        total=budget.trials,
        initial=min(done, budget.trials),
        desc=f"fit standin_{network}",
        disable=not progress,
    )
    while done < budget.trials:
        trial = _ask(study, seed, budget.startup, constant_liar=False)
        config = _suggest(trial)
        calibration = calibration_of(config, frames, seed)
        config = replace(config, temperature=calibration["temperature"])
        table = measure_table(config, select, score, budget.candidates, budget.max_steps, seed)
        value, parts = objective(table, calibration, target)
        trial.set_user_attr("parts", parts)
        trial.set_user_attr("calibration", calibration)
        trial.set_user_attr("table", [_plain(row) for row in table])
        study.tell(trial, value)
        done += 1
        bar.update(1)
        bar.set_postfix(best=f"{study.best_value:.2f}", last=f"{value:.2f}")
    bar.close()
    record = _record(study, network, budget, seed, target)
    record["frame_ms"] = frame_cost(StandinConfig(**record["params"]), frames)
    return record


def frame_cost(config: StandinConfig, frames: Sequence[Frame]) -> float:
    """Milliseconds the model takes per frame, on ``frames`` (after one warm-up frame)."""
    model = StandinPerception(config)
    model.reset(np.random.default_rng(0))
    model(frames[0])
    started = time.perf_counter()
    for frame in frames:
        model(frame)
    return round(1e3 * (time.perf_counter() - started) / len(frames), 3)


def _plain(row: Mapping[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(dict(row), default=float))


def _record(
    study: Any, network: str, budget: FitBudget, seed: int, target: Target
) -> dict[str, Any]:
    from optuna.trial import TrialState

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    best = min(complete, key=lambda t: (t.value, t.number))
    config = StandinConfig(**best.params, temperature=best.user_attrs["calibration"]["temperature"])
    ours = {paper_key(row): row for row in best.user_attrs["table"]}
    rows = []
    for key, theirs in target.rows.items():
        row = ours[key]
        rows.append(
            {
                "method": row["method"],
                "calibrated": key[1],
                "uncertainty_found": key[2],
                **{m: row[m] for m in ("SR", "SR_se", "FPR", "FNR", "FP", "FN")},
                "paper_SR": theirs["SR"],
                "paper_FPR": theirs["FPR"],
                "params": row["params"],
            }
        )
    return {
        "network": network,
        "params": config.to_dict(),
        "objective": round(best.value, 3),
        "parts": best.user_attrs["parts"],
        "calibration": best.user_attrs["calibration"],
        "paper_calibration": dict(target.calibration),
        "rows": rows,
        "trial": best.number,
        "trials": len(complete),
        "seed": seed,
        "budget": budget.__dict__,
        "fit_seconds": round(
            sum((t.datetime_complete - t.datetime_start).total_seconds() for t in complete), 1
        ),
        "history": [
            {
                "trial": t.number,
                "objective": round(t.value, 3),
                **{k: round(v, 3) for k, v in t.user_attrs["parts"].items()},
            }
            for t in complete
        ],
    }


def write_card(record: Mapping[str, Any], path: Path, frame_ms: float | None = None) -> None:
    """The stand-in's card: parameters, T and ECE against the paper's, each row against the
    paper's, and the frame cost."""
    calibration, paper = record["calibration"], record["paper_calibration"]
    lines = [
        f"# `standin_{record['network']}`: a stand-in for the paper's {record['network']}",
        "",
        f"Fitted by `objnav-fit perception --network {record['network']}` "
        f"(seed {record['seed']}, {record['trials']} trials, best trial {record['trial']}, "
        f"objective {record['objective']}); the rows are its fit episodes (training split), "
        "with thresholds chosen by the fit's random search, not the shipped tuning.",
        *_start_lines(record),
        "",
        "## Calibration",
        "",
        "| | ours | paper |",
        "|---|---:|---:|",
        f"| T | {calibration['temperature']:.2f} | – |",
        f"| ECE before (%) | {100 * calibration['ece_before']:.1f} | {paper.get('ece_before', '–')} |",
        f"| ECE after (%) | {100 * calibration['ece_after']:.1f} | {paper.get('ece_after', '–')} |",
        f"| uECE gain (points) | {100 * (calibration['uece_before'] - calibration['uece_after']):.1f} | "
        f"{paper.get('uece_improvement_points', '–')} |",
        f"| pixel accuracy (%) | {100 * calibration['accuracy']:.1f} | – |",
        "",
        "## Fit, row by row (SR and FPR in %)",
        "",
        "| row | SR | paper SR | FPR | paper FPR |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in record["rows"]:
        lines.append(
            f"| {row['method']} | {row['SR']:.1f} ± {row['SR_se']:.1f} | {row['paper_SR']} | "
            f"{row['FPR']:.1f} | {row['paper_FPR']} |"
        )
    lines += ["", "## Parameters", "", "| field | value |", "|---|---:|"]
    lines += [f"| `{name}` | {value:.4g} |" for name, value in record["params"].items()]
    if frame_ms is not None:
        lines += [
            "",
            f"Frame cost: {frame_ms:.2f} ms at 160 × 120 on the fitting machine "
            "(`benchmarks/perception_speed.py` times it beside `seg_rgbd` in one run).",
        ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def _start_lines(record: Mapping[str, Any]) -> list[str]:
    """The card's line on the warm start a fit was given (``--start``), if any."""
    start = record.get("start")
    if not start:
        return []
    best = all(
        abs(record["params"][name] - start["params"].get(name, 0.0)) < 1e-12
        for name in search_space()
    )
    note = f" ({start['note']})" if start.get("note") else ""
    return [
        "",
        f"A warm start was tried as one of the trials: `{start['from']}`{note}. The best "
        f"trial {'is' if best else 'is not'} that warm start.",
    ]


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--network", required=True, choices=NETWORKS, help="the paper's network to stand in for"
    )
    for item in fields(FitBudget):
        parser.add_argument(
            f"--{item.name.replace('_', '-')}",
            type=int,
            default=item.default,
            help=f"{_BUDGET_HELP[item.name]} (default %(default)s)",
        )
    parser.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    parser.add_argument(
        "--out", type=Path, help=f"output folder (default {RESULTS_DIR}/fit_perception)"
    )
    add_update_shipped(parser, "perception/weights/standin_<network>.{json,md}")
    parser.add_argument(
        "--storage",
        type=Path,
        help=f"SQLite file of the trials (default {RESULTS_DIR}/fit_perception/standin_<network>.optuna.db, "
        "whatever --out is): the same command after a kill goes on",
    )
    parser.add_argument(
        "--fresh", action="store_true", help="start afresh (delete the --storage file)"
    )
    parser.add_argument(
        "--start",
        type=Path,
        help="a fit record (standin_<network>.json) whose parameters to try next, e.g. the "
        "shipped fit's (fields it lacks at their defaults): a warm start, kept in the record",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    try:
        budget = FitBudget(**{item.name: getattr(args, item.name) for item in fields(FitBudget)})
    except ValueError as error:
        parser.error(str(error))
    folder = output_path(
        parser, args.out, args.update_shipped, STANDIN_DIR, RESULTS_DIR / "fit_perception"
    )
    storage = args.storage or RESULTS_DIR / "fit_perception" / f"standin_{args.network}.optuna.db"
    if args.fresh and storage.exists():
        storage.unlink()
    storage.parent.mkdir(parents=True, exist_ok=True)
    start, note = None, ""
    if args.start is not None:
        try:
            given = json.loads(args.start.read_text())
            start, note = StandinConfig(**given["params"]), str(given.get("note", ""))
        except (OSError, ValueError, KeyError, TypeError) as error:
            parser.error(f"--start {args.start}: not a fit record ({error})")
    started = time.perf_counter()
    record = fit(
        args.network, budget, args.seed, f"sqlite:///{storage}", not args.no_progress, start
    )
    if start is not None:
        record["start"] = {"from": str(args.start), "note": note, "params": start.to_dict()}
    record["command"] = "objnav-fit perception " + " ".join(sys.argv[1:] if argv is None else argv)
    record["seconds"] = round(time.perf_counter() - started, 1)
    path = fit_path(args.network, folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")
    write_card(record, path.with_suffix(".md"), record["frame_ms"])
    print(
        f"objective {record['objective']} (trial {record['trial']} of {record['trials']}); wrote {path}"
    )


if __name__ == "__main__":
    main()
