"""MapGrid: how a radius becomes cells (ours and the released mapper's)."""

import numpy as np
import pytest

from objnav_env.mapping.grid import MapGrid


@pytest.mark.parametrize("cell_size", [0.05, 0.1])
def test_the_released_disk_is_the_disk_cv2_circle_fills_at_the_agents_cell(cell_size):
    import cv2

    grid = MapGrid.covering((-2.0, -1.0), (3.0, 4.0), cell_size, disk="released")
    rng = np.random.default_rng(0)
    for _ in range(50):
        xy = (float(rng.uniform(-2.5, 3.5)), float(rng.uniform(-1.5, 4.5)))
        radius = float(rng.uniform(0.0, 1.5))
        mask = rng.random(grid.shape) < 0.3
        row = int((xy[1] - grid.origin[1]) / cell_size)
        col = int((xy[0] - grid.origin[0]) / cell_size)
        disk = cv2.circle(
            np.zeros(grid.shape, np.uint8), (col, row), int(radius / cell_size), 1, -1
        ).astype(bool)
        expected = np.flatnonzero((disk & mask).ravel())
        np.testing.assert_array_equal(np.sort(grid.cells_within(mask, xy, radius)), expected)
        assert grid.any_within(mask, xy, radius) == bool(expected.size)


def test_the_released_disk_differs_from_the_centres_rule_only_at_its_rim():
    centres = MapGrid.covering((0.0, 0.0), (4.0, 4.0), 0.05)
    released = MapGrid.covering((0.0, 0.0), (4.0, 4.0), 0.05, disk="released")
    everything = np.ones(centres.shape, bool)
    ours = set(centres.cells_within(everything, (2.01, 2.02), 0.9).tolist())
    theirs = set(released.cells_within(everything, (2.01, 2.02), 0.9).tolist())
    assert len(ours ^ theirs) < 0.1 * len(ours)
    assert ours != theirs


def test_an_unknown_disk_is_refused():
    with pytest.raises(ValueError, match="found disk"):
        MapGrid((0.0, 0.0), 0.05, (4, 4), disk="square")
