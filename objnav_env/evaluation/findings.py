"""How faithfully a results table reproduces the paper's findings.

The suite is meant to stand in for the paper's Habitat experiments, so what matters is not
each number but whether the paper's conclusions come out. :func:`fidelity` compares our rows
of one policy and perception model with the paper's table of the same policy and its
counterpart model (:data:`~objnav_env.evaluation.paper.COUNTERPARTS`) on five findings:

- **Kendall τ** of the methods' SR order (τ-b, over the methods both tables have, ground
  truth left out: it is no method);
- **clear orderings held**: of the pairs of methods whose SR the paper puts at least
  ``min_gap`` points apart, how many our SR orders the same way;
- **gap closed** by weighted averaging: (SR(weighted averaging) − SR(latest)) /
  (SR(ground truth) − SR(latest)), as a fraction;
- **calibration effect**: SR of averaging with calibrated probabilities minus without (both
  with the uncertainty-aware found decision), in points;
- **uncertainty found effect**: SR of calibrated averaging with the uncertainty-aware found
  decision minus without it, in points.

Each finding is None where one of the rows it needs is missing.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from itertools import combinations
from typing import Any

from scipy.stats import kendalltau

from objnav_env.evaluation.paper import PaperKey, paper_key, paper_rows
from objnav_env.mapping.methods.configs import method_name

GROUND_TRUTH: PaperKey = ("ground_truth", False, False)
LATEST: PaperKey = ("latest", False, False)
WEIGHTED_AVERAGING: PaperKey = ("weighted_averaging", True, True)
AVERAGING: PaperKey = ("averaging", True, True)
AVERAGING_UNCALIBRATED: PaperKey = ("averaging", False, True)
AVERAGING_WITHOUT_UNCERTAINTY_FOUND: PaperKey = ("averaging", True, False)


@dataclass(frozen=True)
class Finding:
    """One finding, ours beside the paper's (same unit; None where a row is missing)."""

    ours: float | None
    paper: float | None


@dataclass(frozen=True)
class Fidelity:
    """The paper's findings in one of our tables.

    Attributes:
        table: "shortest_path" or "rl_policy".
        perception: our perception model.
        model: the paper's model compared with.
        methods: the matched methods (our method keys), ground truth excluded.
        kendall_tau: τ-b of the SR order over :attr:`methods` (None with fewer than 3).
        clear_orderings: pairs the paper separates by at least ``min_gap`` SR points.
        clear_orderings_held: of those, how many our SR orders the same way.
        min_gap: the SR points that make an ordering clear.
        gap_closed: the ground truth → latest gap weighted averaging closes (fraction).
        calibration_effect: calibrated minus uncalibrated averaging, SR points.
        uncertainty_found_effect: calibrated averaging with minus without the uncertainty
            found decision, SR points.
    """

    table: str
    perception: str
    model: str
    methods: tuple[str, ...]
    kendall_tau: float | None
    clear_orderings: int
    clear_orderings_held: int
    min_gap: float
    gap_closed: Finding
    calibration_effect: Finding
    uncertainty_found_effect: Finding

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _gap_closed(sr: Mapping[PaperKey, float]) -> float | None:
    if not all(key in sr for key in (GROUND_TRUTH, LATEST, WEIGHTED_AVERAGING)):
        return None
    gap = sr[GROUND_TRUTH] - sr[LATEST]
    return (sr[WEIGHTED_AVERAGING] - sr[LATEST]) / gap if gap > 0 else None


def _difference(sr: Mapping[PaperKey, float], a: PaperKey, b: PaperKey) -> float | None:
    return sr[a] - sr[b] if a in sr and b in sr else None


def _rounded(value: float | None, digits: int) -> float | None:
    return None if value is None else round(float(value), digits)


def fidelity(
    rows: Iterable[Mapping[str, Any]],
    paper: Mapping[str, Any],
    table: str,
    model: str,
    min_gap: float = 5.0,
    stand_ins: Mapping[str, str] | None = None,
) -> Fidelity:
    """The paper's findings in our results ``rows`` of one policy and perception model.

    Args:
        rows: ``evaluate.py`` result rows (``method``, ``calibrated``,
            ``uncertainty_found``, ``perception``, ``SR`` in %); ground-truth rows may have
            perception ``gt``.
        paper: the paper's results (:func:`~objnav_env.evaluation.paper.load_paper_results`).
        table: the paper's table, "shortest_path" or "rl_policy".
        model: the paper's perception model ("emsanet", "segformer", "maskrcnn").
        min_gap: SR points that make one of the paper's orderings clear.
        stand_ins: {paper's method name: our method name} whose rows stand in for the paper's
            instead of our rows of the same name (e.g. ``{"stubborn": "stubborn_released"}``:
            Stubborn as the released code fits it).

    Raises:
        ValueError: the paper has no such table or model, the rows hold more than one
            perception model besides ground truth, or none of a stand-in's rows.
    """
    theirs = paper_rows(dict(paper), table, model)
    if not theirs:
        raise ValueError(f"the paper has no {table!r} table for model {model!r}")
    rows = list(rows)
    perceptions = sorted({r["perception"] for r in rows if r["perception"] != "gt"})
    if len(perceptions) != 1:
        raise ValueError(f"need rows of one perception model besides gt, got {perceptions}")
    stand_ins = dict(stand_ins or {})
    replaced_by = {ours: paper_name for paper_name, ours in stand_ins.items()}
    for ours in replaced_by:
        if not any(method_name(r["method"]) == ours for r in rows):
            raise ValueError(
                f"the {perceptions[0]} {table} rows have no {ours!r} rows to stand in for the paper's"
            )
    ours_sr: dict[PaperKey, float] = {}
    names: dict[PaperKey, str] = {}
    for row in rows:
        key = paper_key(row)
        if key is not None and key[0] in stand_ins:
            continue
        if key is not None and key[0] in replaced_by:
            key = (replaced_by[key[0]], *key[1:])
        if key is not None and key in theirs:
            ours_sr[key], names[key] = float(row["SR"]), row["method"]
    paper_sr = {key: float(theirs[key]["SR"]) for key in theirs}
    methods = [key for key in ours_sr if key != GROUND_TRUTH]
    tau = None
    if len(methods) >= 3:
        tau = float(kendalltau([ours_sr[k] for k in methods], [paper_sr[k] for k in methods])[0])
    clear = held = 0
    for a, b in combinations(methods, 2):
        if abs(paper_sr[a] - paper_sr[b]) >= min_gap:
            clear += 1
            held += (ours_sr[a] - ours_sr[b]) * (paper_sr[a] - paper_sr[b]) > 0
    return Fidelity(
        table=table,
        perception=perceptions[0],
        model=model,
        methods=tuple(names[k] for k in methods),
        kendall_tau=_rounded(tau, 3),
        clear_orderings=clear,
        clear_orderings_held=int(held),
        min_gap=min_gap,
        gap_closed=Finding(_rounded(_gap_closed(ours_sr), 3), _rounded(_gap_closed(paper_sr), 3)),
        calibration_effect=Finding(
            _rounded(_difference(ours_sr, AVERAGING, AVERAGING_UNCALIBRATED), 1),
            _rounded(_difference(paper_sr, AVERAGING, AVERAGING_UNCALIBRATED), 1),
        ),
        uncertainty_found_effect=Finding(
            _rounded(_difference(ours_sr, AVERAGING, AVERAGING_WITHOUT_UNCERTAINTY_FOUND), 1),
            _rounded(_difference(paper_sr, AVERAGING, AVERAGING_WITHOUT_UNCERTAINTY_FOUND), 1),
        ),
    )


def _cell(value: float | None, percent: bool = False, signed: bool = False) -> str:
    if value is None:
        return "–"
    if percent:
        return f"{100 * value:.0f} %"
    return f"{value:+.1f}" if signed else f"{value:.2f}"


def fidelity_markdown(results: Iterable[tuple[str, Fidelity]]) -> str:
    """A markdown table, one line per (label, :class:`Fidelity`), ours beside the paper's."""
    lines = [
        "| table | ours vs paper | methods | Kendall τ | clear orderings held | gap closed by WA "
        "(ours / paper) | calibration effect, SR pts | uncertainty found effect, SR pts |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, f in results:
        held = f"{f.clear_orderings_held} / {f.clear_orderings}" if f.clear_orderings else "–"
        lines.append(
            f"| {label} | `{f.perception}` vs {f.model} | {len(f.methods)} | {_cell(f.kendall_tau)} | "
            f"{held} | {_cell(f.gap_closed.ours, percent=True)} / "
            f"{_cell(f.gap_closed.paper, percent=True)} | "
            f"{_cell(f.calibration_effect.ours, signed=True)} / "
            f"{_cell(f.calibration_effect.paper, signed=True)} | "
            f"{_cell(f.uncertainty_found_effect.ours, signed=True)} / "
            f"{_cell(f.uncertainty_found_effect.paper, signed=True)} |"
        )
    return "\n".join(lines)
