"""The map pipeline: perception → calibration → projection → aggregation → detections.

One :class:`MapPipeline` per env turns each rendered frame into map updates. It runs the
perception model once per frame, projects the depth into map cells once, and *gathers*
the perception output at those cells once per **cell stream** that some method reads:

- ``"ground_truth"``: the simulator's labels (the paper's ground-truth row);
- ``"labels"``: the model's labels (label-only methods);
- ``"calibrated"``: the model's probabilities at its fitted temperature;
- ``"uncalibrated"``: its probabilities at T = 1.

The temperature of each stream is decided here and nowhere else
(:meth:`MapPipeline.temperature`): the fitted one is read from the model the first time a
calibrated stream is attached, so a pipeline without calibrated methods never needs a
calibration record.

Each method is a :class:`TrackedMethod` (its method map + detection counter + found-decision
scorer) fed one stream. The env's own method is :attr:`MapPipeline.main`; a
shared-trajectory evaluation :meth:`~MapPipeline.attach` es more, which then ride along
the same frames, each freezing when it has decided.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from objnav_env.core.frame import CameraIntrinsics, Frame
from objnav_env.mapping.detections import Box, DetectionCounter
from objnav_env.mapping.geometry import GeometryMap
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import MethodMap
from objnav_env.mapping.methods.configs import MethodConfig, build_method_map
from objnav_env.mapping.projection import CellObservation, ProjectionConfig, Projector
from objnav_env.mapping.telemetry import MethodTelemetry, ViewTracker, decision_cells
from objnav_env.perception.base import GoalConditioned, Perception, PerceptionOutput
from objnav_env.task.objectnav import ObjectNavTask
from objnav_env.task.scoring import FoundDecisionScorer

#: The cell streams a method can read (see the module docstring).
STREAMS = ("ground_truth", "labels", "calibrated", "uncalibrated")


def stream_of(spec: MethodConfig) -> str:
    """The cell stream a method configuration reads."""
    if spec.method == "ground_truth":
        return "ground_truth"
    if not spec.uses_probabilities:
        return "labels"
    return "calibrated" if spec.calibrated else "uncalibrated"


@dataclass
class TrackedMethod:
    """One method's map along an episode.

    Attributes:
        key: result label (usually ``spec.key``; tuning uses one per trial).
        map: the built method map.
        stream: the cell stream it reads (:data:`STREAMS`).
        spec: the method configuration, if it was built from one.
        perception: the perception model its results report (``gt`` for ground_truth).
        detections: #FP / #FN counts of its target cells.
        score: its found decision (set by :meth:`reset`).
        frozen: no more updates (set by shared rollouts once it has decided).
        telemetry: when its map showed the goal, and what its found decision accepted.
        views: the pipeline's view tracker it reads (set by :meth:`reset`).
    """

    key: str
    map: MethodMap
    stream: str
    spec: MethodConfig | None = None
    perception: str = ""
    detections: DetectionCounter = field(default_factory=DetectionCounter)
    score: FoundDecisionScorer | None = None
    frozen: bool = False
    telemetry: MethodTelemetry = field(default_factory=MethodTelemetry)
    views: ViewTracker = field(default_factory=ViewTracker)

    def __post_init__(self) -> None:
        if self.stream not in STREAMS:
            raise ValueError(f"unknown cell stream {self.stream!r}; known: {', '.join(STREAMS)}")

    @classmethod
    def build(
        cls,
        spec: MethodConfig,
        perception: str,
        overrides: Mapping[str, Any] | None = None,
        key: str | None = None,
        tuning: str = "shortest_path",
    ) -> TrackedMethod:
        """The map of ``spec`` driven by perception model ``perception`` (parameters of the
        ``tuning`` profile, with ``overrides``)."""
        reported = spec.perception_of(perception)
        method_map = build_method_map(spec, reported, overrides, tuning=tuning)
        return cls(key or spec.key, method_map, stream_of(spec), spec, reported)

    def reset(
        self,
        grid: MapGrid,
        target: int,
        boxes: Mapping[int, Box],
        task: ObjectNavTask,
        views: ViewTracker,
    ) -> None:
        """Start an episode: empty map for category index ``target``, GT boxes of its instances;
        ``views``: the pipeline's tracker of what the frames show."""
        self.map.reset(grid, target)
        self.detections.reset(grid, boxes)
        self.score = FoundDecisionScorer(task)
        self.frozen = False
        self.views = views
        self.telemetry.reset(self.detections.inside_goals)

    def update(self, cells: CellObservation, instances: np.ndarray) -> None:
        """Fuse one frame's cells; ``instances`` (N,) are the GT instance ids at those cells."""
        self.map.update(cells)
        state = self.map.state
        self.detections.update(cells.cells, instances, state.target_cells)
        self.telemetry.update(self.views.step, cells.cells, state.target_cells, state.found_cells)

    def note_decision(
        self, step: int, xy: tuple[float, float], radius: float, replace: bool = False
    ) -> None:
        """Record what lies under a found decision raised at ``step`` at world ``xy`` (metres)
        with found radius ``radius`` (the telemetry; scoring is the scorer's). Only the first
        counts, unless ``replace``."""
        grid = self.map.state.grid
        assert grid is not None, "reset() first"
        accepted = decision_cells(grid, self.map.found_mask(), self.map.target_mask(), xy, radius)
        self.telemetry.decide(step, accepted, self.views, replace)

    def telemetry_metrics(self, end_step: int) -> dict[str, float | str]:
        """The telemetry record of this method's episode, which ended at ``end_step``."""
        return self.telemetry.metrics(end_step, self.views)

    def check_found(
        self, step: int, xy: tuple[float, float], radius: float, path_length: float
    ) -> tuple[bool, bool]:
        """Ask the found rule at world ``xy`` (metres) and score a first decision.

        Returns:
            (found now, this was the first decision and it is correct).
        """
        assert self.score is not None, "reset() first"
        found = self.map.found(xy, radius)
        if not found or self.score.decided:
            return found, False
        return True, self.raise_found(step, xy, path_length, radius)

    def raise_found(
        self, step: int, xy: tuple[float, float], path_length: float, radius: float
    ) -> bool:
        """Score a found decision the *policy* raised at world ``xy`` (metres), whatever the
        found rule says there (``radius``: the found radius, for the telemetry).

        Returns:
            Whether this was the first decision and it is correct.
        """
        assert self.score is not None, "reset() first"
        if not self.score.decided:
            self.note_decision(step, xy, radius)
        return self.score.decide(step, xy, path_length, self.detections.metrics())

    def metrics(self, xy: tuple[float, float], path_length: float) -> dict[str, float | str]:
        """The episode's metrics so far (frozen at the first decision), with its telemetry."""
        assert self.score is not None, "reset() first"
        end = self.score.step if self.score.step is not None else self.views.step
        return self.score.metrics(
            xy, path_length, self.detections.metrics()
        ) | self.telemetry_metrics(end)


@dataclass(frozen=True)
class Perceived:
    """One frame through perception and projection (what the env may memoise per pose).

    Attributes:
        projected: the frame's cells before gathering (:meth:`Projector.project`).
        output: the perception output of the frame.
    """

    projected: CellObservation
    output: PerceptionOutput


class MapPipeline:
    """Perception, calibration, projection, aggregation and detections for one env.

    Args:
        perception: the perception model.
        main: the env's own method (its decisions end the env's episodes).
        projection: which points enter the map (default :class:`ProjectionConfig`).
    """

    def __init__(
        self,
        perception: Perception,
        main: TrackedMethod,
        projection: ProjectionConfig | None = None,
    ) -> None:
        self.perception = perception
        self.main = main
        self.projection = projection or ProjectionConfig()
        self._fitted_temperature: float | None = None
        self._attached: list[TrackedMethod] = []
        self._check_stream(main.stream)
        self.grid: MapGrid | None = None
        self.projector: Projector | None = None
        self.geometry: GeometryMap | None = None
        self._frame: Frame | None = None
        self._perceived: Perceived | None = None
        self._instances: np.ndarray | None = None
        self._cells: dict[str, CellObservation] = {}
        #: What each frame shows (the goal in view, objects' views, GT under the map cells).
        self.views = ViewTracker()

    # ---------------------------------------------------------------- configuration
    def temperature(self, stream: str) -> float:
        """The softmax temperature of a probability stream: the model's fitted one for
        ``"calibrated"``, 1.0 for ``"uncalibrated"``."""
        if stream == "uncalibrated":
            return 1.0
        if stream != "calibrated":
            raise ValueError(f"stream {stream!r} has no probabilities")
        if self._fitted_temperature is None:
            self._fitted_temperature = float(self.perception.fitted_temperature())
        return self._fitted_temperature

    def _check_stream(self, stream: str) -> None:
        if stream in ("calibrated", "uncalibrated"):
            if not self.perception.provides_probabilities:
                raise ValueError(
                    f"the {stream!r} cell stream needs a perception model with class probabilities"
                )
            self.temperature(stream)  # a missing calibration record fails now, not mid-episode

    @property
    def methods(self) -> list[TrackedMethod]:
        """Every method fed by this pipeline: the env's own first, then the attached ones."""
        return [self.main, *self._attached]

    def attach(self, maps: Sequence[TrackedMethod]) -> None:
        """Feed ``maps`` too (replacing previously attached ones) from the next reset on."""
        for method in maps:
            self._check_stream(method.stream)
        self._attached = list(maps)

    def detach(self) -> None:
        """Stop feeding the attached maps."""
        self._attached = []

    def set_scene(self, grid: MapGrid, intrinsics: CameraIntrinsics) -> None:
        """A new scene: its map grid (world frame) and the camera's intrinsics."""
        self.grid = grid
        self.projector = Projector(grid, intrinsics, self.projection)
        self.geometry = GeometryMap(grid)

    # --------------------------------------------------------------------- episodes
    def reset(
        self, target: int, boxes: Mapping[int, Box], task: ObjectNavTask, rng: np.random.Generator
    ) -> None:
        """Start an episode: the perception model draws from ``rng`` (and learns the goal
        ``target`` if it is :class:`GoalConditioned`); every map is emptied."""
        if self.grid is None or self.geometry is None:
            raise RuntimeError("set_scene() first")
        self.perception.reset(rng)
        if isinstance(self.perception, GoalConditioned):
            self.perception.set_goal(target)
        self.geometry.reset()
        self.views.reset(self.grid, task.episode.goal_ids)
        for method in self.methods:
            method.reset(self.grid, target, boxes, task, self.views)

    def perceive(self, frame: Frame, projected: CellObservation | None = None) -> Perceived:
        """Run perception on ``frame`` and project its depth (or reuse ``projected``)."""
        if self.projector is None:
            raise RuntimeError("set_scene() first")
        if projected is None:
            projected = self.projector.project(frame.depth, frame.pose)
        return Perceived(projected, self.perception(frame))

    def update(self, frame: Frame, perceived: Perceived, path_length: float = 0.0) -> None:
        """Fuse one frame into the geometry map and every method that is not frozen
        (``path_length``: metres travelled when it was taken, for the telemetry)."""
        assert self.geometry is not None
        self._frame, self._perceived, self._cells = frame, perceived, {}
        self._instances = frame.instance.ravel()[perceived.projected.pixel]
        self.geometry.update(perceived.projected)
        self.views.update(
            frame.instance,
            frame.semantic,
            frame.depth,
            perceived.projected,
            path_length,
            self.geometry.height.ravel(),
        )
        for method in self.methods:
            if not method.frozen:
                method.update(self.cells(method.stream), self._instances)

    # ------------------------------------------------------------------- read-outs
    def cells(self, stream: str) -> CellObservation:
        """The last frame's cells gathered for ``stream`` (computed on first use)."""
        if self._perceived is None or self._frame is None:
            raise RuntimeError("no frame yet: reset() the env first")
        if stream not in self._cells:
            projected, output = self._perceived.projected, self._perceived.output
            if stream == "ground_truth":
                gathered = Projector.gather(
                    projected, PerceptionOutput(labels=self._frame.semantic)
                )
            elif stream == "labels":
                gathered = Projector.gather(projected, output, probabilities=False)
            elif output.logits is None:
                raise ValueError(
                    f"the perception model gives no probabilities ({stream!r} methods need them)"
                )
            else:
                gathered = Projector.gather(projected, output, self.temperature(stream))
            self._cells[stream] = gathered
        return self._cells[stream]

    @property
    def last_perceived(self) -> Perceived:
        """Perception output and projection of the last frame."""
        if self._perceived is None:
            raise RuntimeError("no frame yet: reset() the env first")
        return self._perceived

    @property
    def last_instances(self) -> np.ndarray:
        """(N,) GT instance id at each cell of the last frame."""
        if self._instances is None:
            raise RuntimeError("no frame yet: reset() the env first")
        return self._instances
