"""Scoring one method's found decision along one episode (the ObjectNav rules).

Every consumer of a found decision scores it here: the env (its own aggregator), the
shared-trajectory evaluation (one scorer per method riding along the same rollout) and
the offline pipelines that need to know when a method decides (Stubborn's features).
"""

from __future__ import annotations

from collections.abc import Mapping

from objnav_env.core.metrics import EpisodeTracker
from objnav_env.task.objectnav import ObjectNavTask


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
    def success(self) -> bool:
        """Whether the first found decision was correct (False before any)."""
        return bool(self._decision and self._decision["success"])

    def decide(self, step: int, xy: tuple[float, float], path_length: float, detections: Mapping[str, float]) -> bool:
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

    def metrics(self, xy: tuple[float, float], path_length: float, detections: Mapping[str, float]) -> dict[str, float]:
        """The episode's metrics: the first decision's, else those at ``xy`` now (no decision)."""
        if self._decision is not None:
            return dict(self._decision)
        return self._metrics(xy, path_length, detections, found=False, success=False)

    def _metrics(
        self, xy: tuple[float, float], path_length: float, detections: Mapping[str, float], found: bool, success: bool
    ) -> dict[str, float]:
        tracker = EpisodeTracker(self.task.episode.geodesic_distance, path_length, found, success)
        return tracker.metrics(self.task.distance_to_goal(xy)) | dict(detections)
