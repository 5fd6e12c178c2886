"""Scoring one method's found decisions along one episode (the ObjectNav rules).

Every consumer of a found decision scores it here: the env (its own method), the
shared-trajectory evaluation (one scorer per method riding along the same rollout) and
the offline pipelines that need to know when a method decides (Stubborn's features).

Two protocols, chosen by name from :data:`PROTOCOLS`:

- ``"until_found"`` (:class:`FoundDecisionScorer`): the ObjectNav rule the env applies to
  its own method: the first found decision ends the method's episode and is scored
  where it was raised; without one, a false negative at the step limit.
- ``"arrival"`` (:class:`ArrivalScorer`): the paper's released shortest-path protocol
  (``sem_objnav/obj_nav/env.py``, the ``_sp_follower`` branch): the expert drives to its view
  point and the episode ends on **arrival**. A found decision raised where it is wrong (not
  a success there) is a false positive and fails the episode, but does not end it; the
  method succeeds if it raised no false decision and its found decision holds at arrival;
  it is a false negative if it arrives without one. Metrics (SPL, distance, #FP/#FN) cover
  the trajectory up to arrival.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol

from objnav_env.core.metrics import EpisodeTracker
from objnav_env.core.registry import Registry
from objnav_env.task.objectnav import ObjectNavTask

#: The method's detection counts so far (#FP / #FN), computed only when a scorer needs them.
DetectionCounts = Callable[[], Mapping[str, float]]


class EpisodeScorer(Protocol):
    """Scores one method along one episode, step by step.

    Attributes:
        done: nothing more to score (the method's map may stop updating).
        step: the step its metrics were fixed at (None while not done).
        decision_step: the step of the found decision that decides the episode (the first
            one, or under ``"arrival"`` the first false one, else the one held at arrival);
            None while there is none.
    """

    done: bool
    step: int | None
    decision_step: int | None

    def observe(
        self,
        step: int,
        xy: tuple[float, float],
        path_length: float,
        found: bool,
        detections: DetectionCounts,
        arrived: bool = False,
    ) -> None:
        """One step: the agent at world ``xy`` (metres) after ``path_length`` metres; ``found``:
        the method's found rule fires here; ``arrived``: the expert has reached its view point."""

    def metrics(
        self, xy: tuple[float, float], path_length: float, detections: Mapping[str, float]
    ) -> dict[str, float]:
        """The episode's metrics (those fixed when done, else as of ``xy`` now)."""


#: Episode scoring protocols by name.
PROTOCOLS: Registry[EpisodeScorer] = Registry("scoring protocol")


@PROTOCOLS.register("until_found")
class FoundDecisionScorer:
    """The first found decision of one method in one episode, and the episode's metrics.

    Only the first decision counts: its success (``task.is_success`` where it was raised),
    SPL, distance to the goal and the detection counts up to it are frozen then. Without a
    decision the metrics are those at the episode's end (a false negative).

    Args:
        task: the episode's task (goal geometry and success rule).
    """

    def __init__(self, task: ObjectNavTask) -> None:
        self.task = task
        self._decision: dict[str, float] | None = None
        self.step: int | None = None

    @property
    def decided(self) -> bool:
        """Whether a found decision has been raised in this episode."""
        return self._decision is not None

    @property
    def done(self) -> bool:
        """Same as :attr:`decided`: the first decision ends the method's episode."""
        return self.decided

    @property
    def decision_step(self) -> int | None:
        """The step of the first found decision (None before it)."""
        return self.step

    @property
    def success(self) -> bool:
        """Whether the first found decision was correct (False before any)."""
        return bool(self._decision and self._decision["success"])

    def observe(
        self,
        step: int,
        xy: tuple[float, float],
        path_length: float,
        found: bool,
        detections: DetectionCounts,
        arrived: bool = False,
    ) -> None:
        """Score the first found decision (``arrived`` plays no part here)."""
        del arrived
        if found and not self.decided:
            self.decide(step, xy, path_length, detections())

    def decide(
        self,
        step: int,
        xy: tuple[float, float],
        path_length: float,
        detections: Mapping[str, float],
    ) -> bool:
        """Record a found decision raised at step ``step`` at world ``xy`` (metres) after
        ``path_length`` metres, with the method's detection counts ``detections`` so far.

        Returns:
            Whether this decision is the episode's first and correct (later ones change
            nothing and return False).
        """
        if self._decision is not None:
            return False
        success = self.task.is_success(xy)
        self._decision = self._metrics(xy, path_length, detections, found=True, success=success)
        self.step = step
        return success

    def metrics(
        self, xy: tuple[float, float], path_length: float, detections: Mapping[str, float]
    ) -> dict[str, float]:
        """The episode's metrics: the first decision's, else those at ``xy`` now (no decision)."""
        if self._decision is not None:
            return dict(self._decision)
        return self._metrics(xy, path_length, detections, found=False, success=False)

    def _metrics(
        self,
        xy: tuple[float, float],
        path_length: float,
        detections: Mapping[str, float],
        found: bool,
        success: bool,
    ) -> dict[str, float]:
        tracker = EpisodeTracker(self.task.episode.geodesic_distance, path_length, found, success)
        return tracker.metrics(self.task.distance_to_goal(xy)) | dict(detections)


@PROTOCOLS.register("arrival")
class ArrivalScorer:
    """The released shortest-path protocol (see the module docstring).

    Args:
        task: the episode's task (goal geometry and success rule).
    """

    def __init__(self, task: ObjectNavTask) -> None:
        self.task = task
        self.false_decision_step: int | None = None
        self.step: int | None = None
        self._final: dict[str, float] | None = None

    @property
    def done(self) -> bool:
        """Arrived: the metrics are fixed."""
        return self._final is not None

    @property
    def decision_step(self) -> int | None:
        """The first false decision's step, else the arrival step if the found decision
        held there (None otherwise)."""
        if self.false_decision_step is not None:
            return self.false_decision_step
        if self._final is not None and self._final["found_false_negative"] == 0.0:
            return self.step
        return None

    def observe(
        self,
        step: int,
        xy: tuple[float, float],
        path_length: float,
        found: bool,
        detections: DetectionCounts,
        arrived: bool = False,
    ) -> None:
        if self.done:
            return
        correct_here = found and self.task.is_success(xy)
        if found and not correct_here and self.false_decision_step is None:
            self.false_decision_step = step
        if arrived:
            self._final = self._metrics(
                xy, path_length, detections(), found_at_arrival=correct_here
            )
            self.step = step

    def metrics(
        self, xy: tuple[float, float], path_length: float, detections: Mapping[str, float]
    ) -> dict[str, float]:
        """The metrics at arrival; an episode that never arrived ends as a false negative
        (or a false positive, if it raised a false decision on the way)."""
        if self._final is not None:
            return dict(self._final)
        return self._metrics(xy, path_length, detections, found_at_arrival=False)

    def _metrics(
        self,
        xy: tuple[float, float],
        path_length: float,
        detections: Mapping[str, float],
        found_at_arrival: bool,
    ) -> dict[str, float]:
        false_decision = self.false_decision_step is not None
        success = found_at_arrival and not false_decision
        tracker = EpisodeTracker(
            self.task.episode.geodesic_distance,
            path_length,
            false_decision or found_at_arrival,
            success,
        )
        return tracker.metrics(self.task.distance_to_goal(xy)) | dict(detections)
