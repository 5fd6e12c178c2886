"""#FP / #FN on small synthetic maps with known answers."""

from __future__ import annotations

import numpy as np

from objnav_env.mapping.detections import DetectionCounter, footprint_box
from objnav_env.mapping.grid import MapGrid

GRID = MapGrid((0.0, 0.0), 0.05, (60, 60))


def flat(rows, cols) -> np.ndarray:
    r, c = np.meshgrid(np.atleast_1d(rows), np.atleast_1d(cols), indexing="ij")
    return (r * GRID.shape[1] + c).ravel()


def show(counter: DetectionCounter, cells: np.ndarray, instances: np.ndarray | None = None) -> None:
    target = np.zeros(GRID.size, dtype=bool)
    target[cells] = True
    counter.update(
        cells, np.zeros(len(cells), np.int64) if instances is None else instances, target
    )


def test_false_detections_are_dilated_components_outside_the_boxes():
    counter = DetectionCounter(dilation=0.1)  # 2 cells
    counter.reset(GRID, {7: (10, 20, 10, 20)})
    show(counter, flat(range(12, 18), range(12, 18)))  # inside the box: not false
    assert counter.false_positives() == 0
    show(counter, flat(40, 40))
    show(counter, flat(40, 43))  # 3 cells apart: the 2-cell dilations touch → one detection
    show(counter, flat(5, 50))
    assert counter.false_positives() == 2
    centres = counter.false_detections()
    assert len(centres) == 2
    assert any(np.allclose(c, (40, 41.5), atol=0.6) for c in centres)


def test_missed_detections_count_seen_instances_never_shown_inside_their_box():
    counter = DetectionCounter()
    counter.reset(GRID, {7: (10, 20, 10, 20), 9: (40, 50, 40, 50), 11: (0, 5, 0, 5)})
    seen = flat(15, 15)
    counter.update(seen, np.array([7]), np.zeros(GRID.size, bool))  # 7 seen, not mapped as target
    counter.update(flat(45, 45), np.array([9]), np.zeros(GRID.size, bool))
    show(counter, flat(44, 44), np.array([9]))  # 9 mapped inside its box
    assert counter.false_negatives() == 1  # 7 (11 was never seen)
    assert counter.metrics() == {"false_detections": 0.0, "missed_detections": 1.0}
    counter.reset(GRID, {7: (10, 20, 10, 20)})
    assert counter.metrics() == {"false_detections": 0.0, "missed_detections": 0.0}


def test_footprint_box_converts_navigation_cells_to_a_grown_map_box():
    nav = np.array([[10, 10], [11, 12]])  # 5 cm navigation cells: x 0.50..0.65, y 0.50..0.60
    grid = MapGrid((0.0, 0.0), 0.025, (100, 100))
    assert footprint_box(nav, 0.05, grid, 0.1) == (16, 28, 16, 30)
    assert footprint_box(nav, 0.05, grid, 0.0) == (20, 24, 20, 26)
