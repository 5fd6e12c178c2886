"""Per-episode telemetry: when the goal was in view, mapped and accepted, and what a decision took.

Two trackers, fed by :class:`~objnav_env.mapping.pipeline.MapPipeline` with every frame:

- :class:`ViewTracker` (one per pipeline, shared by every method of a trajectory): which
  objects each frame shows, from the simulator's instance ids, and the ground truth under
  every map cell (the instance id and category of the highest point seen there, the point
  the ``ground_truth`` row's map shows).
- :class:`MethodTelemetry` (one per method map): the first step its map shows a true goal
  cell, the first step it shows a goal cell that its found rule would accept, true or false,
  and, at its found decision, what lay under the accepted cells.

**In view.** An object is *in view* in a frame when at least :func:`in_view_pixels` of the
frame's pixels with a valid depth (within the camera's range) belong to it: 20 pixels at the
default 160 × 120 camera (0.1 % of the frame), scaled by pixel count for other cameras, so
the rule means the same share of the image whatever the resolution. The goal is in view when
any instance of the target category (the episode's goal instances) is.

**Steps** count frames: 0 is the reset frame, step ``k`` the frame after the ``k``-th action.
Every telemetry value describes one method's episode, which ends at its found decision (or
at the episode's last step), so values never depend on which other methods shared the
trajectory. Step-valued keys are -1 where the event never happened (:data:`NEVER`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from objnav_env.core.categories import CATEGORIES
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.projection import CellObservation

#: Step, instance and count value of an event that never happened (and of telemetry without
#: a decision, for the decision keys).
NEVER = -1

#: Pixels an object must cover (with valid depth) to be in view at the reference resolution.
IN_VIEW_PIXELS = 20

#: The resolution :data:`IN_VIEW_PIXELS` is stated at (the env's default camera), pixels.
REFERENCE_PIXELS = 160 * 120


#: The decision telemetry of an episode without a found decision.
NO_DECISION: Mapping[str, float | str] = {
    "decided_step": float(NEVER),
    "accepted_instance": float(NEVER),
    "accepted_category": "",
    "views_of_accepted": float(NEVER),
}


def in_view_pixels(width: int, height: int) -> int:
    """The in-view pixel threshold of a ``width`` × ``height`` camera (20 at 160 × 120, the
    same share of the frame at every resolution)."""
    return max(1, int(np.ceil(IN_VIEW_PIXELS * width * height / REFERENCE_PIXELS)))


class ViewTracker:
    """What each frame shows, and the ground truth under every map cell, over one episode.

    Attributes:
        step: the last frame's step (-1 before the first).
        goal_in_view: per step, whether the goal was in view.
        first_seen_path: metres travelled when the goal was first in view (-1 never).
        cell_instance: (cells,) int32 GT instance id of the highest point seen in each cell
            (0: structure or unobserved).
        cell_category: (cells,) uint8 GT category index of the same point.
    """

    def __init__(self) -> None:
        self.step = NEVER
        self.goal_in_view: list[bool] = []
        self.first_seen_path = float(NEVER)
        self.cell_instance = np.zeros(0, dtype=np.int32)
        self.cell_category = np.zeros(0, dtype=np.uint8)
        self._views = np.zeros(0, dtype=np.int64)
        self._goal_ids = np.zeros(0, dtype=np.int64)

    def reset(self, grid: MapGrid, goal_ids: Iterable[int]) -> None:
        """Start an episode on ``grid`` whose goal instances are ``goal_ids``."""
        self._goal_ids = np.array([int(i) for i in goal_ids], dtype=np.int64)
        self.step = NEVER
        self.goal_in_view = []
        self.first_seen_path = float(NEVER)
        if self.cell_instance.size != grid.size:
            self.cell_instance = np.zeros(grid.size, dtype=np.int32)
            self.cell_category = np.zeros(grid.size, dtype=np.uint8)
        self.cell_instance.fill(0)
        self.cell_category.fill(0)
        self._views = np.zeros(0, dtype=np.int64)

    def update(
        self,
        instance: np.ndarray,
        semantic: np.ndarray,
        depth: np.ndarray,
        projected: CellObservation,
        path_length: float,
        highest: np.ndarray,
    ) -> None:
        """One frame: its (H, W) instance ids, categories and depth (metres, 0 invalid), its
        projected cells, the metres travelled so far, and ``highest``: (cells,) the highest
        point seen per cell *including* this frame, metres (the geometry map's heights, so
        that the heights are kept once)."""
        self.step += 1
        threshold = in_view_pixels(instance.shape[1], instance.shape[0])
        pixels = np.bincount(instance[depth > 0].ravel())
        in_view = pixels >= threshold
        if in_view.size > self._views.size:
            self._views = np.pad(self._views, (0, in_view.size - self._views.size))
        self._views[: in_view.size] += in_view
        goals = self._goal_ids[self._goal_ids < in_view.size]
        seen = bool(in_view[goals].any())
        self.goal_in_view.append(seen)
        if seen and self.first_seen_path < 0:
            self.first_seen_path = float(path_length)
        # This frame's point is the cell's highest, with the ground_truth method's 1 mm
        # tolerance: comparing with the height after the frame is the same test as comparing
        # with the one before, since a point is always within 1 mm of itself.
        higher = projected.height >= highest[projected.cells] - 1e-3
        index, pixel = projected.cells[higher], projected.pixel[higher]
        self.cell_instance[index] = instance.ravel()[pixel]
        self.cell_category[index] = semantic.ravel()[pixel]

    def views(self, instance_id: int) -> int:
        """Frames so far in which ``instance_id`` was in view."""
        return int(self._views[instance_id]) if 0 <= instance_id < self._views.size else 0

    def seen_metrics(self, end_step: int) -> dict[str, float]:
        """``first_seen``, ``seen_steps`` and ``path_to_first_seen`` of an episode that ended
        at ``end_step`` (frames after it do not count)."""
        shown = self.goal_in_view[: end_step + 1]
        first = shown.index(True) if True in shown else NEVER
        return {
            "first_seen": float(first),
            "seen_steps": float(sum(shown)),
            "path_to_first_seen": self.first_seen_path if first != NEVER else float(NEVER),
        }


class MethodTelemetry:
    """One method's telemetry over one episode (see the module docstring).

    Attributes:
        first_mapped: first step its map showed a cell of a true goal instance as the target.
        first_true: first step a true goal cell passed its found rule.
        first_false: first step a cell outside every goal passed its found rule.
        decision: the telemetry of its found decision, once raised (else None).
    """

    def __init__(self) -> None:
        self.first_mapped = NEVER
        self.first_true = NEVER
        self.first_false = NEVER
        self.decision: dict[str, float | str] | None = None
        self._inside = np.zeros(0, dtype=bool)

    def reset(self, inside_goals: np.ndarray) -> None:
        """Start an episode; ``inside_goals``: (cells,) bool flat map of the goal boxes."""
        self._inside = inside_goals
        self.first_mapped = self.first_true = self.first_false = NEVER
        self.decision = None

    def update(
        self, step: int, cells: np.ndarray, target_cells: np.ndarray, found_cells: np.ndarray
    ) -> None:
        """After the method fused frame ``step``: ``cells`` (N,) the flat cells it updated,
        ``target_cells`` / ``found_cells`` its (cells,) read-outs (methods write them only at
        the cells they update, so only those need looking at)."""
        if NEVER not in (self.first_mapped, self.first_true, self.first_false):
            return
        inside = self._inside[cells]
        if self.first_mapped == NEVER and (target_cells[cells] & inside).any():
            self.first_mapped = step
        found = found_cells[cells]
        if self.first_true == NEVER and (found & inside).any():
            self.first_true = step
        if self.first_false == NEVER and (found & ~inside).any():
            self.first_false = step

    def decide(
        self,
        step: int,
        accepted: np.ndarray,
        views: ViewTracker,
        replace: bool = False,
    ) -> None:
        """Record the found decision raised at ``step`` on the flat map cells ``accepted``
        (those under the decision: its found-rule cells within the found radius); only the
        first counts, unless ``replace``."""
        if self.decision is not None and not replace:
            return
        instance, category = accepted_object(accepted, views.cell_instance, views.cell_category)
        self.decision = {
            "decided_step": float(step),
            "accepted_instance": float(instance),
            "accepted_category": category,
            "views_of_accepted": float(views.views(instance)) if instance > 0 else float(NEVER),
        }

    def metrics(self, end_step: int, views: ViewTracker) -> dict[str, float | str]:
        """The telemetry record of the method's episode, which ended at ``end_step``."""
        decision = self.decision or NO_DECISION

        def until_end(step: int) -> float:
            return float(step if step <= end_step else NEVER)

        return {
            **views.seen_metrics(end_step),
            "first_mapped": until_end(self.first_mapped),
            "first_true": until_end(self.first_true),
            "first_false": until_end(self.first_false),
            **decision,
        }


def accepted_object(
    accepted: np.ndarray, cell_instance: np.ndarray, cell_category: np.ndarray
) -> tuple[int, str]:
    """The GT object under the accepted flat map cells: the most common instance id among
    them (ties: the smaller id) and its category name; instance 0 (structure: floor, wall)
    takes the most common category. ``(-1, "")`` for no cells."""
    if accepted.size == 0:
        return NEVER, ""
    instances = cell_instance[accepted]
    objects = instances[instances > 0]
    if objects.size:
        ids, counts = np.unique(objects, return_counts=True)
        instance = int(ids[np.argmax(counts)])
        category = np.bincount(cell_category[accepted][instances == instance]).argmax()
        return instance, CATEGORIES[int(category)]
    category = np.bincount(cell_category[accepted]).argmax()
    return 0, CATEGORIES[int(category)]


def decision_cells(
    grid: MapGrid,
    found_mask: np.ndarray,
    target_mask: np.ndarray,
    xy: tuple[float, float],
    radius: float,
) -> np.ndarray:
    """The flat map cells under a found decision at world ``xy`` (metres): the found-rule
    cells within ``radius``, else (a decision the policy raised where the rule does not fire)
    the target cells within it."""
    cells = grid.cells_within(found_mask, xy, radius)
    return cells if cells.size else grid.cells_within(target_mask, xy, radius)
