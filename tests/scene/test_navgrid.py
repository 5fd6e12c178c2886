import numpy as np
import pytest

from helpers import box_part, two_room_parts
from objnav_env.scene.navigation.navgrid import (
    NavGridConfig,
    build_navgrid,
    footprint_mask,
    geodesic_field,
)


def test_free_space_respects_walls_box_and_doorway():
    grid = build_navgrid(two_room_parts())
    assert grid.is_free((1.0, 1.0))
    assert not grid.is_free((3.0, 2.0))  # inside the box
    assert not grid.is_free((0.1, 1.0))  # robot would touch the wall
    assert grid.is_free((5.05, 2.0))  # centre of the 1 m doorway
    assert not grid.is_free((5.05, 1.0))  # inside the wall between the rooms
    assert not grid.is_free((20.0, 20.0))  # outside the grid


def test_geodesic_goes_through_the_doorway():
    grid = build_navgrid(two_room_parts(with_box=False))
    goal = grid.world_to_cell(np.array([[7.0, 0.7]]))
    field = grid.geodesic_distances(goal)
    start = grid.world_to_cell(np.array([3.0, 0.7]))
    straight = 4.0
    via_door = np.hypot(5.05 - 3.0, 2.0 - 0.7) + np.hypot(7.0 - 5.05, 2.0 - 0.7)
    distance = field[start[0], start[1]]
    assert distance > straight + 0.5
    assert distance == pytest.approx(via_door, rel=0.1)


def test_geodesic_field_on_a_small_grid():
    free = np.ones((5, 5), bool)
    free[1:4, 2] = False  # a wall in the middle column
    field = geodesic_field(free, np.array([[2, 0]]), 1.0)
    assert field[2, 0] == 0
    assert field[2, 1] == 1
    assert not np.isfinite(field[2, 2])
    assert field[2, 4] == pytest.approx(
        2 * np.sqrt(2) + 4, abs=1e-5
    )  # around the wall, no corner cutting
    weighted = geodesic_field(free, np.array([[2, 0]]), 1.0, cost=np.full((5, 5), 2.0))
    assert weighted[2, 4] == pytest.approx(2 * field[2, 4])


def test_footprint_mask_is_conservative():
    part = box_part((0.33, 0.21, 0.5), (1.0, 1.0))
    mask = footprint_mask(np.asarray(part.mesh.triangles), (0.0, 0.0), 0.05, (40, 40))
    rows, cols = np.nonzero(mask)
    assert cols.min() * 0.05 <= 1.0 - 0.165 and (cols.max() + 1) * 0.05 >= 1.0 + 0.165
    assert rows.min() * 0.05 <= 1.0 - 0.105 and (rows.max() + 1) * 0.05 >= 1.0 + 0.105
    assert mask.sum() <= (0.33 / 0.05 + 2) * (0.21 / 0.05 + 2)


def test_config_validation():
    with pytest.raises(ValueError, match="collision_margin"):
        NavGridConfig(cell_size=0.1, collision_margin=0.05)
    with pytest.raises(ValueError, match="cell_size"):
        NavGridConfig(cell_size=0.0)


def _full_grid_footprint(triangles, origin, cell_size, shape):
    """footprint_mask's definition on the whole grid at once (4x sub-cells, cv2 fill, dilation)."""
    import cv2

    sub = 4
    fine = np.zeros((shape[0] * sub, shape[1] * sub), dtype=np.uint8)
    polygons = list(
        np.round((triangles[:, :, :2] - np.asarray(origin)) * (sub / cell_size) * 16).astype(
            np.int32
        )
    )
    for polygon in polygons:
        cv2.fillConvexPoly(fine, polygon, 1, lineType=cv2.LINE_8, shift=4)
    cv2.polylines(fine, polygons, True, 1, lineType=cv2.LINE_8, shift=4)
    fine = cv2.dilate(fine, np.ones((3, 3), np.uint8))
    return fine.reshape(shape[0], sub, shape[1], sub).max(axis=(1, 3)).astype(bool)


def test_footprint_window_equals_the_whole_grid_rasterisation():
    from objnav_env.scene.navigation.navgrid import footprint_mask

    rng = np.random.default_rng(5)
    shape, cell = (40, 60), 0.05
    for _ in range(60):
        centre = rng.uniform(-0.5, 3.5, size=2)  # some triangles cross or leave the grid
        count = int(rng.integers(1, 6))
        xy = centre + rng.normal(0, 0.3, size=(count, 3, 2))
        triangles = np.concatenate([xy, rng.uniform(0, 1, size=(count, 3, 1))], axis=2)
        np.testing.assert_array_equal(
            footprint_mask(triangles, (0.0, 0.0), cell, shape),
            _full_grid_footprint(triangles, (0.0, 0.0), cell, shape),
        )
