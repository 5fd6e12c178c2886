"""Per-episode telemetry on hand-built frames whose story is known: when the goal came into
view, when the map showed it, when a look-alike passed the found rule, what a decision took."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.mapping.geometry import GeometryMap
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.projection import CellObservation
from objnav_env.mapping.telemetry import (
    NEVER,
    MethodTelemetry,
    ViewTracker,
    decision_cells,
    in_view_pixels,
)

GRID = MapGrid((0.0, 0.0), 0.05, (40, 40))  # 2 m x 2 m
H, W = 120, 160
SOFA, CHAIR, FLOOR = CATEGORY_INDEX["sofa"], CATEGORY_INDEX["chair"], CATEGORY_INDEX["floor"]
GOAL, LOOKALIKE = 7, 3  # instance ids: the sofa (goal) and a chair that looks like one
GOAL_CELLS = [r * 40 + c for r in range(10, 13) for c in range(10, 13)]
CHAIR_CELLS = [r * 40 + c for r in range(30, 33) for c in range(30, 33)]


def inside_goal() -> np.ndarray:
    inside = np.zeros(GRID.size, dtype=bool)
    inside[[r * 40 + c for r in range(9, 14) for c in range(9, 14)]] = True  # the goal's box
    return inside


def frame(goal_px: int = 0, chair_px: int = 0, goal_depth: bool = True):
    """(instance, semantic, depth) images showing ``goal_px`` pixels of the sofa and
    ``chair_px`` of the chair (the rest floor at 1 m)."""
    instance = np.zeros((H, W), dtype=np.int32)
    semantic = np.full((H, W), FLOOR, dtype=np.uint8)
    depth = np.ones((H, W), dtype=np.float32)
    flat_i, flat_s, flat_d = instance.ravel(), semantic.ravel(), depth.ravel()
    flat_i[:goal_px], flat_s[:goal_px] = GOAL, SOFA
    if not goal_depth:
        flat_d[:goal_px] = 0.0
    flat_i[goal_px : goal_px + chair_px], flat_s[goal_px : goal_px + chair_px] = LOOKALIKE, CHAIR
    return instance, semantic, depth


def cells(index: list[int], label: int, first_pixel: int) -> CellObservation:
    """Cells whose top-most points are pixels ``first_pixel...``, all labelled ``label``."""
    n = len(index)
    return CellObservation(
        cells=np.asarray(index, dtype=np.int64),
        height=np.full(n, 0.5, np.float32),
        distance=np.full(n, 1.0, np.float32),
        pixel=np.arange(first_pixel, first_pixel + n, dtype=np.int64),
        labels=np.full(n, label, np.uint8),
    )


class Episode:
    """One method (latest: every target label passes its found rule) fed frame by frame."""

    def __init__(self) -> None:
        self.views, self.telemetry = ViewTracker(), MethodTelemetry()
        self.geometry = GeometryMap(GRID)
        self.method_map = METHODS.build("latest")
        self.views.reset(GRID, [GOAL])
        self.method_map.reset(GRID, SOFA)
        self.telemetry.reset(inside_goal())

    def step(self, images, observed: CellObservation, path: float = 0.0) -> None:
        instance, semantic, depth = images
        self.geometry.update(observed)
        self.views.update(instance, semantic, depth, observed, path, self.geometry.height.ravel())
        self.method_map.update(observed)
        state = self.method_map.state
        self.telemetry.update(
            self.views.step, observed.cells, state.target_cells, state.found_cells
        )

    def decide_at(self, xy: tuple[float, float]) -> None:
        accepted = decision_cells(
            GRID, self.method_map.found_mask(), self.method_map.target_mask(), xy, 0.3
        )
        self.telemetry.decide(self.views.step, accepted, self.views)

    def record(self, end_step: int | None = None) -> dict:
        return self.telemetry.metrics(self.views.step if end_step is None else end_step, self.views)


def test_the_in_view_threshold_is_one_share_of_the_frame():
    assert in_view_pixels(160, 120) == 20
    assert in_view_pixels(320, 240) == 80
    assert in_view_pixels(32, 24) == 1


def test_a_look_alike_accepted_before_the_goal_was_in_view():
    episode = Episode()
    floor = cells([0, 1, 2], FLOOR, 0)
    episode.step(frame(), floor)  # step 0: nothing
    # Step 1: the chair (60 px) is labelled sofa on its cells: a false cell passes the rule.
    episode.step(frame(chair_px=60), cells(CHAIR_CELLS, SOFA, 0), path=0.4)
    episode.step(frame(goal_px=19, chair_px=60), floor, path=0.8)  # 19 px: not in view
    episode.step(frame(goal_px=40, goal_depth=False), floor, path=1.0)  # no depth: not in view
    episode.decide_at((1.575, 1.575))  # on the chair's cells, at step 3
    record = episode.record()
    assert record == {
        "first_seen": NEVER,
        "seen_steps": 0.0,
        "path_to_first_seen": NEVER,
        "first_mapped": NEVER,
        "first_true": NEVER,
        "first_false": 1.0,
        "decided_step": 3.0,
        "accepted_instance": float(LOOKALIKE),
        "accepted_category": "chair",
        "views_of_accepted": 2.0,  # steps 1 and 2 showed the chair
    }


def test_the_goal_seen_then_mapped_then_accepted():
    episode = Episode()
    episode.step(frame(), cells([0], FLOOR, 0))
    episode.step(frame(goal_px=25), cells(GOAL_CELLS, FLOOR, 0), path=0.5)  # seen, missed
    episode.step(frame(goal_px=25), cells(GOAL_CELLS, FLOOR, 0), path=0.7)
    episode.step(frame(goal_px=30), cells(GOAL_CELLS, SOFA, 0), path=0.9)  # mapped, accepted
    episode.step(frame(), cells([0], FLOOR, 0), path=1.1)
    episode.decide_at((0.575, 0.575))
    record = episode.record()
    assert (record["first_seen"], record["seen_steps"], record["path_to_first_seen"]) == (
        1.0,
        3.0,
        0.5,
    )
    assert (record["first_mapped"], record["first_true"], record["first_false"]) == (
        3.0,
        3.0,
        NEVER,
    )
    assert record["accepted_instance"] == GOAL and record["accepted_category"] == "sofa"
    assert record["views_of_accepted"] == 3.0 and record["decided_step"] == 4.0
    # A method whose episode ended at step 2 reports nothing of what came later.
    early = episode.record(end_step=2)
    assert (early["first_seen"], early["seen_steps"], early["first_mapped"]) == (1.0, 2.0, NEVER)


def test_a_decision_on_structure_names_its_category_and_no_instance():
    episode = Episode()
    wall = cells(GOAL_CELLS, SOFA, 0)  # the wall's pixels (instance 0) labelled sofa
    instance, semantic, depth = frame()
    semantic[:] = CATEGORY_INDEX["wall"]
    episode.step((instance, semantic, depth), wall)
    episode.decide_at((0.575, 0.575))
    record = episode.record()
    # The cells lie inside the goal's box, so they count as the goal's on the map.
    assert record["first_mapped"] == 0.0
    assert (record["accepted_instance"], record["accepted_category"]) == (0.0, "wall")
    assert record["views_of_accepted"] == NEVER


@pytest.mark.parametrize("first_decision_only", [True, False])
def test_only_the_first_decision_counts_unless_replaced(first_decision_only):
    episode = Episode()
    episode.step(frame(goal_px=30, chair_px=60), cells(CHAIR_CELLS, SOFA, 30))  # chair pixels
    episode.step(frame(goal_px=30, chair_px=60), cells(GOAL_CELLS, SOFA, 0))  # goal pixels
    episode.decide_at((1.575, 1.575))
    accepted = decision_cells(
        GRID, episode.method_map.found_mask(), episode.method_map.target_mask(), (0.575, 0.575), 0.3
    )
    episode.telemetry.decide(1, accepted, episode.views, replace=not first_decision_only)
    expected = "chair" if first_decision_only else "sofa"
    assert episode.record()["accepted_category"] == expected


def test_no_decision_reports_none():
    episode = Episode()
    episode.step(frame(), cells([0], FLOOR, 0))
    record = episode.record()
    assert record["decided_step"] == record["accepted_instance"] == NEVER
    assert record["accepted_category"] == ""
