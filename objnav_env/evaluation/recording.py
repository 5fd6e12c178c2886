"""Episode recordings in Rerun: one ``.rrd`` file per episode, scrubbed along a step timeline.

Needs the ``viewer`` extra (``pip install -e ".[viewer]"``, i.e. ``rerun-sdk``); view a file
with ``rerun DIR/episode_0003.rrd`` (or ``rerun --web-viewer …`` in a browser).

What an episode holds (entity paths; the timeline is ``step``, 0 = the reset frame):

- ``episode``: the episode, its target, the perception model and methods (static text);
- ``camera/rgb``, ``camera/depth`` (metres), ``camera/truth`` (ground-truth categories),
  ``camera/labels`` and ``camera/confidence`` (the perception model's labels and the
  probability of its label at the env's temperature, 0-255; absent for label-only models).
  RGB is stored as JPEG (quality 90), depth in millimetres;
- ``map/explored`` (free / occupied cells of the geometry map), ``map/agent`` (pose) and
  ``map/path`` (the path so far), ``map/goals`` (the boxes of the goal instances). Maps are
  drawn north up: image row 0 is the grid's last row, one pixel per map cell;
- ``methods/<key>/labels`` (the method's category map), ``methods/<key>/belief`` (cells it
  accepts as the target, candidates it refuses so far, rejected cells),
  ``methods/<key>/uncertainty`` and the rule's own memory
  (:meth:`~objnav_env.mapping.methods.base.MethodMap.evidence`: hits and views, the
  goal's fused probability …), every ``map_every`` steps and at the method's decision;
- ``methods/<key>/false_detections`` / ``missed_detections`` (#FP / #FN so far);
- ``methods/<key>/decision``: the found decision as an event (its step, success, what it
  accepted) and, at the episode's end, the record's failure class
  (:mod:`objnav_env.evaluation.failures`).

Two ways in: ``evaluate.py --record DIR`` (every method of a shared trajectory), or
:class:`RecordEpisodes`, a Gymnasium wrapper that records the env's own method.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from objnav_env.core.categories import CATEGORIES
from objnav_env.envs.info import episode_record
from objnav_env.envs.objnav_env import ObjNavEnv
from objnav_env.envs.rendering import PALETTE
from objnav_env.evaluation.failures import failure_class, has_telemetry
from objnav_env.mapping.pipeline import TrackedMethod
from objnav_env.perception.calibration import softmax

#: Classes of the ``map/explored`` and ``methods/<key>/belief`` images.
EXPLORED_CLASSES = (
    (0, "unknown", (25, 25, 25, 255)),
    (1, "free", (200, 200, 200, 255)),
    (2, "occupied", (60, 60, 60, 255)),
)
BELIEF_CLASSES = (
    (0, "none", (0, 0, 0, 0)),  # transparent: the method's labels show beneath
    (1, "candidate", (255, 190, 0, 255)),
    (2, "accepted", (230, 30, 30, 255)),
    (3, "rejected", (70, 110, 255, 255)),
)
#: Draw order of the map layers (higher on top).
_UNDER, _OVER, _MARKS = 1.0, 2.0, 10.0


def rerun_module() -> Any:
    """``rerun``, or an ImportError that says how to install it."""
    try:
        import rerun
    except ImportError as error:  # pragma: no cover - the test extra installs it
        raise ImportError(
            'recordings need rerun-sdk: pip install -e ".[viewer]" (or pip install rerun-sdk)'
        ) from error
    return rerun


def _unit_interval(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] as a uint8 image (0-255), a quarter of float32's bytes."""
    return np.round(np.clip(values, 0.0, 1.0) * 255.0).astype(np.uint8)


def _north_up(layer: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(layer[::-1])


class EpisodeRecorder:
    """Writes one episode of an :class:`~objnav_env.envs.objnav_env.ObjNavEnv` to ``path``.

    Call :meth:`log_step` after the reset and after every step, :meth:`log_decision` when a
    method decides, then :meth:`close` with the episode's records.

    Args:
        path: the ``.rrd`` file to write (its folder is created).
        env: the env, right after its reset (wrappers allowed).
        rows: the methods to record (default: the env's own).
        map_every: log the map layers every this many steps (and at decisions and the end);
            the camera and pose are logged every step.
    """

    def __init__(
        self,
        path: Path,
        env: gym.Env,
        rows: Sequence[TrackedMethod] | None = None,
        map_every: int = 5,
    ) -> None:
        if map_every < 1:
            raise ValueError(f"map_every must be >= 1, got {map_every}")
        rr = self.rr = rerun_module()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.base: ObjNavEnv = env.unwrapped
        self.rows = list(rows) if rows is not None else [self.base.main_method]
        self.map_every = map_every
        episode = self.base.task.episode
        self.stream = rr.RecordingStream("objnav_env", recording_id=str(episode.episode_id))
        self.stream.save(str(self.path))
        self._path_xy: list[tuple[float, float]] = []
        self._decided: set[str] = set()
        self._last_map_step = -1
        #: The last step logged.
        self.last_step = 0
        self._log_static(episode)

    # ------------------------------------------------------------------ static
    def blueprint(self) -> Any:
        """The viewer's layout: the camera and the perception on the left, the geometry map
        and each method's belief (with the agent, its path and the goals drawn over them) on
        the right, the decisions and detection counts below."""
        import rerun.blueprint as rrb

        overlays = ["map/path", "map/agent", "map/goals"]
        camera = rrb.Vertical(
            rrb.Spatial2DView(origin="camera/rgb", name="camera"),
            rrb.Tabs(
                *(
                    rrb.Spatial2DView(origin=f"camera/{name}", name=name)
                    for name in ("labels", "confidence", "truth", "depth")
                )
            ),
        )
        maps = rrb.Grid(
            rrb.Spatial2DView(name="explored", origin="/", contents=["map/explored", *overlays]),
            *(
                rrb.Spatial2DView(
                    name=row.key,
                    origin="/",
                    contents=[f"methods/{row.key}/labels", f"methods/{row.key}/belief", *overlays],
                )
                for row in self.rows
            ),
        )
        below = rrb.Horizontal(
            rrb.TextLogView(origin="/methods", name="decisions"),
            rrb.TimeSeriesView(origin="/methods", name="#FP / #FN"),
            rrb.TextDocumentView(origin="/episode", name="episode"),
        )
        return rrb.Blueprint(
            rrb.Vertical(
                rrb.Horizontal(camera, maps, column_shares=[1, 2]), below, row_shares=[3, 1]
            ),
            rrb.BlueprintPanel(state="collapsed"),
            rrb.SelectionPanel(state="collapsed"),
        )

    def _log_static(self, episode: Any) -> None:
        rr, base = self.rr, self.base
        self.stream.send_blueprint(self.blueprint())
        categories = [
            rr.AnnotationInfo(id=index, label=name, color=tuple(int(c) for c in PALETTE[index]))
            for index, name in enumerate(CATEGORIES)
        ]
        self.stream.log("/", rr.AnnotationContext(categories), static=True)
        self.stream.log(
            "map/explored",
            rr.AnnotationContext([rr.AnnotationInfo(i, n, c) for i, n, c in EXPLORED_CLASSES]),
            static=True,
        )
        for row in self.rows:
            self.stream.log(
                f"methods/{row.key}/belief",
                rr.AnnotationContext([rr.AnnotationInfo(i, n, c) for i, n, c in BELIEF_CLASSES]),
                static=True,
            )
        rows_total = base.map_grid.shape[0]
        boxes = list(base.main_method.detections.boxes.items())
        if boxes:
            self.stream.log(
                "map/goals",
                rr.Boxes2D(
                    mins=[(c0, rows_total - r1) for _, (r0, r1, c0, c1) in boxes],
                    sizes=[(c1 - c0, r1 - r0) for _, (r0, r1, c0, c1) in boxes],
                    labels=[f"goal {instance}" for instance, _ in boxes],
                    colors=[(0, 220, 0)] * len(boxes),
                    draw_order=_MARKS,
                ),
                static=True,
            )
        description = {
            "episode_id": episode.episode_id,
            "scene": episode.scene,
            "target": episode.target,
            "perception": base.config.perception,
            "methods": [row.key for row in self.rows],
            "map cell size (m)": base.map_grid.cell_size,
        }
        self.stream.log(
            "episode",
            rr.TextDocument(
                "```json\n" + json.dumps(description, indent=1) + "\n```",
                media_type="text/markdown",
            ),
            static=True,
        )

    # ------------------------------------------------------------------ steps
    def _map_point(self, x: float, y: float) -> tuple[float, float]:
        grid = self.base.map_grid
        col = (x - grid.origin[0]) / grid.cell_size
        row = (y - grid.origin[1]) / grid.cell_size
        return (col, grid.shape[0] - row)

    def log_step(self, step: int, distance_to_goal: float | None = None) -> None:
        """Log the frame, perception and pose of ``step`` (and the maps when due)."""
        rr, base, stream = self.rr, self.base, self.stream
        stream.set_time("step", sequence=int(step))
        self.last_step = int(step)
        frame = base.last_frame
        stream.log("camera/rgb", rr.Image(frame.rgb).compress(jpeg_quality=90))
        millimetres = np.round(np.clip(frame.depth, 0.0, 65.0) * 1000.0).astype(np.uint16)
        stream.log("camera/depth", rr.DepthImage(millimetres, meter=1000.0))
        stream.log("camera/truth", rr.SegmentationImage(frame.semantic))
        if base.config.perception != "gt":
            output = base.last_perception
            stream.log("camera/labels", rr.SegmentationImage(output.labels))
            if output.logits is not None:
                stream_name = "calibrated" if base.config.calibrated else "uncalibrated"
                probabilities = softmax(output.logits, base.mapper.temperature(stream_name))
                stream.log("camera/confidence", rr.Image(_unit_interval(probabilities.max(axis=0))))
        pose = base.pose
        point = self._map_point(pose.x, pose.y)
        self._path_xy.append(point)
        heading = (np.cos(pose.yaw) * 8.0, -np.sin(pose.yaw) * 8.0)  # pixels, north up
        stream.log(
            "map/agent",
            rr.Arrows2D(
                origins=[point], vectors=[heading], colors=[(0, 120, 255)], draw_order=_MARKS
            ),
        )
        stream.log(
            "map/path",
            rr.LineStrips2D([self._path_xy], colors=[(0, 120, 255)], draw_order=_MARKS),
        )
        if distance_to_goal is not None:
            stream.log("metrics/distance_to_goal", rr.Scalars([float(distance_to_goal)]))
        for row in self.rows:
            counts = row.detections.metrics()
            stream.log(
                f"methods/{row.key}/false_detections", rr.Scalars([counts["false_detections"]])
            )
            stream.log(
                f"methods/{row.key}/missed_detections", rr.Scalars([counts["missed_detections"]])
            )
        if step % self.map_every == 0:
            self.log_maps(step)

    def log_env_step(self, info: Mapping[str, Any]) -> None:
        """Log a reset or step of the env's own method from its ``info``: :meth:`log_step`,
        and its found decision when the env raised one."""
        step = int(info["steps"])
        self.log_step(step, info.get("distance_to_goal"))
        if info.get("found"):
            self.log_decision(
                self.base.main_method.key,
                step,
                bool(info["is_success"]),
                str(info.get("accepted_category", "")),
            )

    def log_maps(self, step: int) -> None:
        """Log the geometry map and every recorded method's layers at ``step``."""
        if step == self._last_map_step:
            return
        rr, stream, base = self.rr, self.stream, self.base
        stream.set_time("step", sequence=int(step))
        self._last_map_step = step
        geometry = base.geometry
        explored = np.zeros(base.map_grid.shape, dtype=np.uint8)
        explored[geometry.explored] = 1
        explored[geometry.occupied] = 2
        stream.log("map/explored", rr.SegmentationImage(_north_up(explored), draw_order=_UNDER))
        for row in self.rows:
            method_map = row.map
            entity = f"methods/{row.key}"
            stream.log(
                f"{entity}/labels",
                rr.SegmentationImage(_north_up(method_map.labels()), draw_order=_UNDER),
            )
            belief = method_map.belief()
            layer = np.zeros(base.map_grid.shape, dtype=np.uint8)
            layer[belief.candidate] = 1
            layer[belief.accepted] = 2
            layer[belief.rejected] = 3
            stream.log(f"{entity}/belief", rr.SegmentationImage(_north_up(layer), draw_order=_OVER))
            if belief.uncertainty is not None:
                stream.log(
                    f"{entity}/uncertainty", rr.Image(_unit_interval(_north_up(belief.uncertainty)))
                )
            for name, values in method_map.evidence().items():
                stream.log(f"{entity}/{name}", rr.Image(_north_up(values).astype(np.float16)))

    def log_decision(self, row_key: str, step: int, success: bool, accepted: str = "") -> None:
        """The found decision of method ``row_key`` at ``step`` (once per method)."""
        if row_key in self._decided:
            return
        self._decided.add(row_key)
        self.log_maps(step)
        rr = self.rr
        self.stream.set_time("step", sequence=int(step))
        what = f" (accepted {accepted})" if accepted else ""
        self.stream.log(
            f"methods/{row_key}/decision",
            rr.TextLog(
                f"found at step {step}: {'success' if success else 'FALSE target'}{what}",
                level=rr.TextLogLevel.INFO if success else rr.TextLogLevel.WARN,
            ),
        )

    def close(self, records: Mapping[str, Mapping[str, Any]] | None = None) -> None:
        """At the last step logged: the last maps, each method's outcome and failure class;
        then finish the file.

        Args:
            records: ``{row key: episode record}`` (the evaluation's records); without them
                only the maps are logged.
        """
        step = self.last_step
        self.log_maps(step)
        rr = self.rr
        self.stream.set_time("step", sequence=step)
        for key, record in (records or {}).items():
            outcome = failure_class(record) if has_telemetry(record) else ""
            self.stream.log(
                f"methods/{key}/decision",
                rr.TextLog(
                    f"episode end: success {bool(record.get('success'))}"
                    + (f", class {outcome}" if outcome else ""),
                    level=rr.TextLogLevel.INFO if record.get("success") else rr.TextLogLevel.WARN,
                ),
            )
        self.stream.flush()
        self.stream.disconnect()


class RecordEpisodes(gym.Wrapper):
    """Records every episode of an ObjNav env to ``directory`` (one ``.rrd`` per episode,
    named by the episode id) with its own method's maps and decision.

    Example:
        >>> env = RecordEpisodes(gym.make("objnav_env:ObjNav-v0", perception="seg_rgbd",
        ...                               method="weighted_averaging"), "recordings")

    Args:
        env: an ObjNav env.
        directory: the output folder.
        map_every: see :class:`EpisodeRecorder`.
    """

    def __init__(self, env: gym.Env, directory: str | Path, map_every: int = 5) -> None:
        super().__init__(env)
        if not isinstance(env.unwrapped, ObjNavEnv):
            raise TypeError(
                f"RecordEpisodes records ObjNav envs, got {type(env.unwrapped).__name__}"
            )
        rerun_module()
        self.directory = Path(directory)
        self.map_every = map_every
        self.recorder: EpisodeRecorder | None = None
        self.paths: list[Path] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._finish(None)
        observation, info = self.env.reset(**kwargs)
        path = self.directory / f"{info['episode_id']}.rrd"
        self.recorder = EpisodeRecorder(path, self.env, map_every=self.map_every)
        self.recorder.log_env_step(info)
        self.paths.append(path)
        return observation, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        if self.recorder is not None:
            self.recorder.log_env_step(info)
            if terminated or truncated:
                self._finish({self.env.unwrapped.main_method.key: episode_record(info)})
        return observation, reward, terminated, truncated, info

    def _finish(self, records: Mapping[str, Mapping[str, Any]] | None) -> None:
        if self.recorder is not None:
            self.recorder.close(records)
            self.recorder = None

    def close(self) -> None:
        self._finish(None)
        super().close()
