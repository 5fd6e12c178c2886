"""Why episodes fail, from their records' telemetry: one class per episode, and what was accepted.

Every episode record falls in exactly one class (:data:`FAILURE_CLASSES`), read from the
telemetry of :mod:`objnav_env.mapping.telemetry` (steps are -1 where an event never happened):

- ``success``;
- ``false_before_seen``: a false target accepted before the goal was ever in view;
- ``false_after_seen``: a false target accepted after the goal had been in view;
- ``never_seen``: no decision, and the goal was never in view (exploration);
- ``seen_not_mapped``: no decision; the goal was in view but the map never showed it;
- ``mapped_not_accepted``: no decision; the map showed the goal but its found rule never
  accepted a goal cell (the method's evidence threshold held it back);
- ``accepted_not_reached``: no decision although the found rule accepted a goal cell: the
  step limit came before the agent stood within the found radius of it (under the arrival
  protocol, the expert arrived where the decision no longer held).

The no-decision classes are sorted by the furthest the goal got (accepted, then mapped, then
seen), so a goal mapped from a glimpse below the in-view threshold counts as mapped.

For the verifying planners (``frontier_verify``, ``frontier_found`` and their students) the
candidate log they add to records gives a second view, :func:`candidate_class`
(:data:`CANDIDATE_CLASSES`): which of their episodes without a decision gave up on a
candidate, or ran out of steps while verifying one.

:func:`false_exposure` splits the false-positive rate into what perception and the policy each
add: how often the map held a look-alike that its found rule accepted (``false_exposed``, % of
episodes: a false cell passed the rule before the episode's decision or end) and how often the
episode then ended on a false decision (``false_taken``, % of those episodes). A policy that
drives to every target cell its map shows takes more of the same exposure.
:func:`exposure_by_order` splits the exposed episodes by what came first: a look-alike the
rule accepted before the goal had ever been in view (then it is the only candidate the map
shows), or the goal's first view.

:func:`confusion` counts the accepted category against the target over the decisions, which
shows what a false decision mistook for the target. The command is
``objnav-failures RESULTS.json...`` (:mod:`objnav_env.pipelines.failures`); ``evaluate.py``
prints the breakdown under its table.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from objnav_env.core.metrics import TELEMETRY_KEYS

#: The classes, in the order tables and figures show them.
FAILURE_CLASSES: tuple[str, ...] = (
    "success",
    "false_before_seen",
    "false_after_seen",
    "never_seen",
    "seen_not_mapped",
    "mapped_not_accepted",
    "accepted_not_reached",
)

#: One line per class, for legends and the docs.
CLASS_DESCRIPTIONS: dict[str, str] = {
    "success": "success",
    "false_before_seen": "false target accepted before the goal was in view",
    "false_after_seen": "false target accepted after the goal was in view",
    "never_seen": "goal never in view (exploration)",
    "seen_not_mapped": "goal in view but never mapped",
    "mapped_not_accepted": "goal mapped but never accepted by the found rule",
    "accepted_not_reached": "goal accepted, step limit before the agent reached it",
}


#: The classes of the verifying planners' candidate log (:func:`candidate_class`).
CANDIDATE_CLASSES: tuple[str, ...] = (
    "success",
    "false_decision",
    "no_decision_gave_up",
    "no_decision_verifying",
    "no_decision_unseen",
)


def candidate_class(record: Mapping[str, Any]) -> str:
    """The candidate-log class of an episode record: ``false_decision``; without a decision,
    ``no_decision_gave_up`` (the planner gave up on a candidate: still refused after its step
    budget or view points), ``no_decision_verifying`` (the step limit came while verifying
    one) or ``no_decision_unseen`` (no candidate verified; every episode without a decision
    of a policy that keeps no candidate log)."""
    if record["success"]:
        return "success"
    if record.get("found_false_positive"):
        return "false_decision"
    if record.get("gave_up_budget", 0) + record.get("gave_up_viewpoints", 0) > 0:
        return "no_decision_gave_up"
    if record.get("verifying_at_end", 0) > 0:
        return "no_decision_verifying"
    return "no_decision_unseen"


def candidate_markdown(rows: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A markdown table of the :func:`candidate_class` shares (percent) per row."""
    body = []
    for label, records in rows.items():
        shares = _shares([candidate_class(r) for r in records], CANDIDATE_CLASSES)
        body.append([label, str(len(records)), *(f"{shares[c]:.1f}" for c in CANDIDATE_CLASSES)])
    return _markdown(("row", "episodes", *CANDIDATE_CLASSES), body)


def has_telemetry(record: Mapping[str, Any]) -> bool:
    """Whether a record carries the telemetry (records written before it do not)."""
    return all(key in record for key in TELEMETRY_KEYS)


def failure_class(record: Mapping[str, Any]) -> str:
    """The class of one episode record (see the module docstring).

    Raises:
        ValueError: the record has no telemetry (re-run the evaluation that wrote it).
    """
    if not has_telemetry(record):
        missing = [key for key in TELEMETRY_KEYS if key not in record]
        raise ValueError(
            f"episode record {record.get('episode_id', '?')!r} has no telemetry ({', '.join(missing)}): "
            "re-run the evaluation that wrote it to classify its failures"
        )
    if record["success"]:
        return "success"
    if record["found_false_positive"]:
        seen = 0 <= record["first_seen"] <= record["decided_step"]
        return "false_after_seen" if seen else "false_before_seen"
    if record["first_true"] >= 0:
        return "accepted_not_reached"
    if record["first_mapped"] >= 0:
        return "mapped_not_accepted"
    if record["first_seen"] >= 0:
        return "seen_not_mapped"
    return "never_seen"


def false_exposure(records: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """``false_exposed``: % of episodes in which a false cell passed the found rule (before the
    decision, or the end); ``false_taken``: % of those that ended on a false decision (NaN when
    none was exposed). A false decision is almost always one on a false cell that passed the
    rule, so the false-positive rate is about ``false_exposed × false_taken / 100``; the
    exceptions are decisions on a true goal cell that the success test still refused (17 of
    the 9,125 false decisions in the shipped records with telemetry)."""
    exposed = [r for r in records if r["first_false"] >= 0]
    return {
        "false_exposed": round(100.0 * len(exposed) / max(len(records), 1), 1),
        "false_taken": _taken(exposed),
    }


def _taken(episodes: Sequence[Mapping[str, Any]]) -> float:
    """% of ``episodes`` that ended on a false decision (one decimal; NaN for none)."""
    if not episodes:
        return float("nan")
    return round(100.0 * sum(1 for r in episodes if r["found_false_positive"]) / len(episodes), 1)


#: The keys of :func:`exposure_by_order`, in table order.
ORDER_KEYS: tuple[str, ...] = (
    "lookalike_first",
    "taken_lookalike_first",
    "goal_first",
    "taken_goal_first",
)


def exposure_by_order(records: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """The exposed episodes (:func:`false_exposure`) by what came first.

    ``lookalike_first``: % of episodes in which a false cell passed the found rule before the
    goal had ever been in view (``first_false`` before ``first_seen``, or the goal never in
    view), so the look-alike was the only target the map showed; ``goal_first``: % in which
    the goal had been in view by then. ``taken_lookalike_first`` / ``taken_goal_first``: % of
    each that ended on a false decision (NaN when there are none).
    """
    exposed = [r for r in records if r["first_false"] >= 0]
    first = [r for r in exposed if not 0 <= r["first_seen"] <= r["first_false"]]
    after = [r for r in exposed if 0 <= r["first_seen"] <= r["first_false"]]
    total = max(len(records), 1)
    return {
        "lookalike_first": round(100.0 * len(first) / total, 1),
        "taken_lookalike_first": _taken(first),
        "goal_first": round(100.0 * len(after) / total, 1),
        "taken_goal_first": _taken(after),
    }


def order_markdown(rows: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A markdown table of :func:`exposure_by_order` per row (``{label: records}``, with
    telemetry)."""
    body = []
    for label, records in rows.items():
        split = exposure_by_order(records)
        body.append([label, str(len(records)), *(_cell(split[k]) for k in ORDER_KEYS)])
    return _markdown(("row", "episodes", *ORDER_KEYS), body)


def failure_breakdown(records: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """Percent of episodes per class, plus ``episodes``, :func:`false_exposure`,
    :func:`exposure_by_order` and the decision telemetry's means: ``views_true`` /
    ``views_false`` (frames that showed the accepted object before a correct / false decision)
    and ``first_seen_path`` (metres to the goal's first view, over episodes that saw it)."""
    records = list(records)
    if not records:
        raise ValueError("no episode records")
    share = _shares([failure_class(r) for r in records], FAILURE_CLASSES)

    def mean(values: Sequence[float]) -> float:
        return round(float(np.mean(values)), 1) if values else float("nan")

    views_true = [r["views_of_accepted"] for r in records if r["success"]]
    views_false = [
        r["views_of_accepted"]
        for r in records
        if r["found_false_positive"] and r["views_of_accepted"] >= 0
    ]
    paths = [r["path_to_first_seen"] for r in records if r["first_seen"] >= 0]
    return {
        "episodes": len(records),
        **share,
        **false_exposure(records),
        **exposure_by_order(records),
        "views_true": mean(views_true),
        "views_false": mean(views_false),
        "first_seen_path": mean(paths),
    }


def confusion(
    records: Iterable[Mapping[str, Any]], false_only: bool = False
) -> dict[str, Counter[str]]:
    """``{target: Counter(accepted category)}`` over the episodes with a found decision
    (only the false ones with ``false_only``); a decision on no target cell counts as
    ``"nothing"``."""
    table: dict[str, Counter[str]] = {}
    for record in records:
        if record.get("decided_step", -1) < 0:
            continue
        if false_only and not record["found_false_positive"]:
            continue
        accepted = record["accepted_category"] or "nothing"
        table.setdefault(record["target"], Counter())[accepted] += 1
    return table


def breakdown_markdown(rows: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A markdown table of :func:`failure_breakdown` per row (``{label: records}``); rows
    without telemetry are listed as such."""
    columns = (
        "episodes",
        *FAILURE_CLASSES,
        "false_exposed",
        "false_taken",
        "views_true",
        "views_false",
    )
    body = []
    for label, records in rows.items():
        if not records or not all(has_telemetry(r) for r in records):
            body.append([label, *(["–"] * len(columns))])
            continue
        breakdown = failure_breakdown(records)
        body.append([label, *(_cell(breakdown[c]) for c in columns)])
    return _markdown(("row", *columns), body)


def confusion_markdown(records: Iterable[Mapping[str, Any]], false_only: bool = True) -> str:
    """A markdown table of :func:`confusion`: one row per target, one column per accepted
    category (the most frequent first)."""
    table = confusion(records, false_only)
    totals: Counter[str] = Counter()
    for counts in table.values():
        totals.update(counts)
    if not totals:
        return "(no decisions)" if not false_only else "(no false decisions)"
    accepted = [name for name, _ in totals.most_common()]
    body = [[target, *(str(table[target].get(a, 0)) for a in accepted)] for target in sorted(table)]
    return _markdown(("target", *accepted), body)


def _shares(classes: Sequence[str], names: Sequence[str]) -> dict[str, float]:
    """Percent of ``classes`` that are each of ``names`` (one decimal)."""
    return {name: round(100.0 * classes.count(name) / max(len(classes), 1), 1) for name in names}


def _markdown(header: Sequence[str], body: Iterable[Sequence[str]]) -> str:
    """A markdown table: the first column left-aligned, the others right-aligned."""
    lines = ["| " + " | ".join(header) + " |", "|---|" + "---:|" * (len(header) - 1)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def _cell(value: float) -> str:
    if isinstance(value, int):
        return str(value)
    return "–" if np.isnan(value) else f"{value:.1f}"
