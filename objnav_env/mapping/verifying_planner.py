"""Uncertainty-aware frontier planning: drive to accepted targets, verify candidates, give up.

The plain :class:`~objnav_env.mapping.frontier_planner.FrontierPlanner` drives to any cell the
method *shows* as the target. With learned perception many of those cells are refused
by the method's found rule (too uncertain, too few views), so it parks next to them until
the step limit. :class:`VerifyingPlanner` reads the method's
:class:`~objnav_env.mapping.methods.base.Belief` instead and, each step:

1. if any target cell is *accepted*, seeks it (the found decision fires on arrival); an
   accepted target it cannot reach on the current map is set aside for ``budget_steps``
   steps, so it does not block the rest of the search;
2. otherwise, if there is a *candidate* (connected target evidence the rule refuses so far,
   of at least ``min_cells`` cells, not given up), *verifies* the nearest one: it drives to
   view points within the found radius of it, faces it for ``dwell_steps`` at each, and
   moves on to a view point at least ``viewpoint_spacing`` from the used ones, so the
   method gets close views from new directions;
3. a candidate still refused after ``budget_steps`` steps or ``viewpoints`` view points (or
   with no view point left to reach) is *given up*: its cells, grown by ``dismiss_margin``,
   are ignored for the rest of the episode, and the planner keeps exploring;
4. otherwise it explores frontiers exactly like the plain planner, never seeking refused
   or rejected cells.

It reads only the agent's own map and pose (the belief is the method's state), so a
learned policy can be given the same plan as a hint. :attr:`VerifyingPlanner.log` records
what happened to each candidate, which is what the evaluation's failure analysis reads.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from objnav_env.mapping.frontier_planner import (
    FrontierConfig,
    FrontierPlanner,
    Plan,
    PlannerView,
    dilate,
    grid_cell,
    look_around_steps,
)
from objnav_env.task.robot import wrap_angle

#: Why verification of a candidate ended.
OUTCOMES = ("accepted", "vanished", "budget", "viewpoints")


@dataclass(frozen=True)
class VerifyConfig:
    """Attributes:
    budget_steps: steps spent on one candidate before giving it up.
    viewpoints: view points looked from before giving a candidate up.
    viewpoint_spacing: a new view point lies at least this far from the used ones, metres.
    dwell_steps: steps spent facing the candidate at each view point.
    facing_tolerance_deg: facing means the candidate's centre is within this angle.
    min_cells: smaller candidates (map cells) are not worth a detour.
    merge_distance: candidate cells this close form one candidate, metres.
    dismiss_margin: around a given-up candidate, evidence stays ignored this far, metres.
    """

    budget_steps: int = 60
    viewpoints: int = 3
    viewpoint_spacing: float = 0.6
    dwell_steps: int = 2
    facing_tolerance_deg: float = 20.0
    min_cells: int = 3
    merge_distance: float = 0.3
    dismiss_margin: float = 0.3

    def __post_init__(self) -> None:
        for name in ("budget_steps", "viewpoints", "dwell_steps", "min_cells"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"VerifyConfig.{name} must be a positive int, got {value!r}")
        for name in (
            "viewpoint_spacing",
            "facing_tolerance_deg",
            "merge_distance",
            "dismiss_margin",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"VerifyConfig.{name} must be a finite number >= 0, got {value!r}")


@dataclass
class CandidateRecord:
    """What happened to one verified candidate.

    Attributes:
        centre: world (x, y) of its cells when verification started, metres.
        started: planner step at which verification started.
        steps: steps spent on it.
        viewpoints: view points looked from.
        outcome: one of :data:`OUTCOMES`, or "" while still being verified.
    """

    centre: tuple[float, float]
    started: int
    steps: int = 0
    viewpoints: int = 0
    outcome: str = ""


@dataclass
class _Focus:
    cells: np.ndarray  # (H, W) bool, the candidate's cells
    record: CandidateRecord
    used: np.ndarray  # (H, W) bool, cells near view points already used
    dwell: int = 0


class VerifyingPlanner:
    """Frontier planning over the method's belief (see the module docstring).

    Call :meth:`step` exactly once per env step with a :class:`PlannerView` that carries
    the belief (``ObjNavEnv.planner_view(with_belief=True)``).

    Args:
        frontier: settings of the underlying frontier planner.
        verify: settings of candidate verification.
    """

    def __init__(
        self, frontier: FrontierConfig = FrontierConfig(), verify: VerifyConfig = VerifyConfig()
    ) -> None:
        self.config = frontier
        self.verify = verify
        self.frontier = FrontierPlanner(frontier)
        self.reset()

    def reset(self) -> None:
        self.frontier.reset()
        self._steps = 0
        self._dismissed: np.ndarray | None = None
        self._unreachable = np.zeros((0, 0), dtype=bool)
        self._unreachable_since = 0
        self._focus: _Focus | None = None
        self.log: list[CandidateRecord] = []

    def summary(self) -> dict[str, int]:
        """Counts over the episode: candidates verified, and how each verification ended
        (``candidates``, ``verified_accepted``, ``verified_vanished``, ``gave_up_budget``,
        ``gave_up_viewpoints``, ``verifying_at_end``) and the steps spent verifying."""
        counts = {
            "candidates": len(self.log),
            "verify_steps": sum(record.steps for record in self.log),
        }
        names = {
            "accepted": "verified_accepted",
            "vanished": "verified_vanished",
            "budget": "gave_up_budget",
            "viewpoints": "gave_up_viewpoints",
            "": "verifying_at_end",
        }
        for outcome, name in names.items():
            counts[name] = sum(record.outcome == outcome for record in self.log)
        return counts

    @property
    def dismissed(self) -> np.ndarray | None:
        """(H, W) bool cells whose target evidence was given up (None before the first step)."""
        return self._dismissed

    def step(self, view: PlannerView) -> Plan:
        """Record the pose and last collision, and plan from the current belief."""
        belief = view.belief
        if belief is None:
            raise ValueError(
                "VerifyingPlanner needs the method's belief: use env.planner_view(with_belief=True)"
            )
        self._steps += 1
        if self._steps <= look_around_steps(
            view.robot
        ):  # the initial look-around: no decisions yet
            return self.frontier.step(view)
        if self._dismissed is None or self._dismissed.shape != belief.accepted.shape:
            self._dismissed = np.zeros(belief.accepted.shape, dtype=bool)
            self._unreachable = np.zeros(belief.accepted.shape, dtype=bool)
        accepted = belief.accepted & ~self._unreachable
        if accepted.any():
            self._end_focus("accepted")
            plan = self.frontier.step(view, target=accepted)
            if not plan.look_around and not plan.seeking_target:
                # No way to within the found radius of it on the current map (boxed in by
                # furniture, or seen through a gap): set it aside so candidates and frontiers
                # are not blocked by it, and look again once the map has grown.
                self._unreachable |= accepted
                self._unreachable_since = self._steps
            return plan
        if (
            self._unreachable.any()
            and self._steps - self._unreachable_since >= self.verify.budget_steps
        ):
            self._unreachable[:] = False
        nothing = np.zeros_like(belief.accepted)
        focus = self._choose_focus(view, belief.candidate & ~self._dismissed)
        if focus is None:
            return self.frontier.step(view, target=nothing)
        record = focus.record
        record.steps += 1
        cell = view.grid.cell_size
        if record.steps > self.verify.budget_steps or record.viewpoints >= self.verify.viewpoints:
            self._give_up(
                "budget" if record.steps > self.verify.budget_steps else "viewpoints", cell
            )
            return self.frontier.step(view, target=nothing)
        plan = self.frontier.step(view, target=focus.cells, avoid=focus.used)
        if not plan.seeking_target:  # no view point left to reach: the plan explores instead
            self._give_up("viewpoints", cell)
            return plan
        if plan.waypoint is not None:
            return replace(plan, verifying=True)
        centre = self._centre(view, focus.cells)
        facing = abs(
            wrap_angle(
                float(np.arctan2(centre[1] - view.pose.y, centre[0] - view.pose.x)) - view.pose.yaw
            )
        )
        if facing <= np.deg2rad(self.verify.facing_tolerance_deg):
            focus.dwell += 1
            if (
                focus.dwell >= self.verify.dwell_steps
            ):  # this view point is used: the next one lies elsewhere
                focus.dwell = 0
                record.viewpoints += 1
                row, col = (
                    int(v)
                    for v in grid_cell(
                        view.grid, view.pose.x, view.pose.y, view.grid.cell_size, view.grid.shape
                    )
                )
                cv2.circle(
                    focus.used.view(np.uint8),
                    (col, row),
                    int(round(self.verify.viewpoint_spacing / cell)),
                    1,
                    -1,
                )
        return Plan(False, None, seeking_target=True, verifying=True, look_at=np.array(centre))

    # ---------------------------------------------------------------- candidates

    def _choose_focus(self, view: PlannerView, candidate: np.ndarray) -> _Focus | None:
        """The candidate being verified: the previous one as it is now, else the nearest."""
        cell = view.grid.cell_size
        merged = dilate(candidate, int(round(self.verify.merge_distance / cell)))
        count, labels = cv2.connectedComponents(merged.view(np.uint8), connectivity=8)
        sizes = (
            np.bincount(labels[candidate], minlength=count) if count > 1 else np.zeros(count, int)
        )
        big = [k for k in range(1, count) if sizes[k] >= self.verify.min_cells]
        focus = self._focus
        if focus is not None:
            overlap = [int(np.count_nonzero(focus.cells & (labels == k))) for k in big]
            if big and max(overlap) > 0:
                focus.cells = candidate & (labels == big[int(np.argmax(overlap))])
                return focus
            self._end_focus("vanished")
        if not big:
            return None
        xs, ys = view.grid.cell_centres()
        rows, cols = np.nonzero(candidate)
        component = labels[rows, cols]
        distance = np.hypot(xs[cols] - view.pose.x, ys[rows] - view.pose.y)
        nearest = min(big, key=lambda k: float(distance[component == k].min()))
        cells = candidate & (labels == nearest)
        record = CandidateRecord(centre=self._centre(view, cells), started=self._steps)
        self.log.append(record)
        self._focus = _Focus(cells=cells, record=record, used=np.zeros_like(candidate))
        return self._focus

    def _end_focus(self, outcome: str) -> None:
        if self._focus is not None:
            self._focus.record.outcome = outcome
            self._focus = None

    def _give_up(self, outcome: str, cell: float) -> None:
        assert self._focus is not None and self._dismissed is not None
        self._dismissed |= dilate(self._focus.cells, int(round(self.verify.dismiss_margin / cell)))
        self._end_focus(outcome)

    @staticmethod
    def _centre(view: PlannerView, cells: np.ndarray) -> tuple[float, float]:
        rows, cols = np.nonzero(cells)
        xs, ys = view.grid.cell_centres()
        return float(xs[cols].mean()), float(ys[rows].mean())
