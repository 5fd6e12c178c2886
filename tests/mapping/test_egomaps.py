"""Ego-centric crops: rotation, translation, pooling and channels."""

from __future__ import annotations

import numpy as np
import pytest

from objnav_env.mapping.egomaps import EgoMapConfig, EgoMaps
from objnav_env.mapping.grid import MapGrid

GRID = MapGrid((0.0, 0.0), 0.05, (200, 200))  # 10 m x 10 m


def maps_with_target_at(x: float, y: float, size: float = 0.2):
    explored = np.ones(GRID.shape, bool)
    occupied = np.zeros(GRID.shape, bool)
    target = np.zeros(GRID.shape, bool)
    rows, cols = GRID.window((x, y), size / 2)
    target[rows, cols] = occupied[rows, cols] = True
    return explored, occupied, target


def target_centre(crop: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(crop[2])
    return np.array([rows.mean(), cols.mean()])


@pytest.mark.parametrize(
    "yaw, expected",  # (row, col) direction of an object 1 m along +x, in crop pixels from the centre
    [(0.0, (-1, 0)), (np.pi / 2, (0, 1)), (np.pi, (1, 0)), (-np.pi / 2, (0, -1))],
)
def test_crops_rotate_with_the_agent(yaw, expected):
    egomaps = EgoMaps(EgoMapConfig(local_size=3.0, global_size=15.0, pixels=60), GRID)
    crops = egomaps((5.0, 5.0, yaw), *maps_with_target_at(6.0, 5.0))
    for name, size in (("local", 3.0), ("global", 15.0)):
        offset = target_centre(crops[name]) - 29.5
        np.testing.assert_allclose(offset, np.array(expected) * 60 / size, atol=1.0)


def test_crops_translate_with_the_agent():
    egomaps = EgoMaps(EgoMapConfig(local_size=3.0, pixels=60), GRID)
    maps = maps_with_target_at(6.0, 5.0)
    near = target_centre(egomaps((5.5, 5.0, 0.0), *maps)["local"])
    far = target_centre(egomaps((5.0, 5.0, 0.0), *maps)["local"])
    assert near[0] - far[0] == pytest.approx(0.5 * 20, abs=1.0)  # 20 px per metre, moved 0.5 m closer


def test_global_crop_max_pools_so_small_targets_survive():
    egomaps = EgoMaps(EgoMapConfig(global_size=15.0, pixels=32), GRID)  # 47 cm pixels
    crops = egomaps((5.0, 5.0, 0.3), *maps_with_target_at(7.03, 3.97, size=0.05))  # one 5 cm cell
    assert crops["global"][2].sum() >= 255


def test_channels_and_out_of_map_pixels():
    config = EgoMapConfig(pixels=32, uncertainty=True)
    egomaps = EgoMaps(config, GRID)
    explored, occupied, target = maps_with_target_at(1.0, 1.0)
    uncertainty = np.full(GRID.shape, 0.5, np.float32)
    crops = egomaps((0.2, 0.2, np.pi), explored, occupied, target, uncertainty)  # facing out of the map
    crop = crops["global"]
    assert crop.shape == (4, 32, 32) and crop.dtype == np.uint8
    assert config.channels == ("free", "occupied", "target", "uncertainty")
    assert set(np.unique(crop[:3])) <= {0, 255}
    # Outside the map (the agent is near the corner): nothing is free, occupied or uncertain.
    assert not crop[:, 0, 0].any()
    assert crop[3].max() == 128
    with pytest.raises(ValueError, match="pixels"):
        EgoMapConfig(pixels=4)
