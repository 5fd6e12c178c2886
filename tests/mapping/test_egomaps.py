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
    assert near[0] - far[0] == pytest.approx(
        0.5 * 20, abs=1.0
    )  # 20 px per metre, moved 0.5 m closer


def test_global_crop_max_pools_so_small_targets_survive():
    egomaps = EgoMaps(EgoMapConfig(global_size=15.0, pixels=32), GRID)  # 47 cm pixels
    crops = egomaps((5.0, 5.0, 0.3), *maps_with_target_at(7.03, 3.97, size=0.05))  # one 5 cm cell
    assert crops["global"][2].sum() >= 255


def test_channels_and_out_of_map_pixels():
    config = EgoMapConfig(pixels=32, uncertainty=True)
    egomaps = EgoMaps(config, GRID)
    explored, occupied, target = maps_with_target_at(1.0, 1.0)
    uncertainty = np.full(GRID.shape, 0.5, np.float32)
    crops = egomaps(
        (0.2, 0.2, np.pi), explored, occupied, target, uncertainty
    )  # facing out of the map
    crop = crops["global"]
    assert crop.shape == (4, 32, 32) and crop.dtype == np.uint8
    assert config.channels == ("free", "occupied", "target", "uncertainty")
    assert set(np.unique(crop[:3])) <= {0, 255}
    # Outside the map (the agent is near the corner): nothing is free, occupied or uncertain.
    assert not crop[:, 0, 0].any()
    assert crop[3].max() == 128
    with pytest.raises(ValueError, match="pixels"):
        EgoMapConfig(pixels=4)


def _reference_crop(pose, layers, grid, size, pixels, uncertainty=None):
    """The crop by its definition, one output pixel at a time: the maximum of every layer over
    the pixel's s × s samples, each taken at the cell under it (0 off the map)."""
    x, y, yaw = pose
    pixel = size / pixels
    sub = max(int(np.ceil(pixel / grid.cell_size)), 1)
    channels = len(layers) + (uncertainty is not None)
    image = np.zeros((channels, pixels, pixels), np.float64)
    for i in range(pixels):
        for j in range(pixels):
            for a in range(sub):
                for b in range(sub):
                    forward = -((i * sub + a + 0.5) * (pixel / sub) - size / 2)
                    right = (j * sub + b + 0.5) * (pixel / sub) - size / 2
                    wx = x + forward * np.cos(yaw) + right * np.sin(yaw)
                    wy = y + forward * np.sin(yaw) - right * np.cos(yaw)
                    col = int(np.floor((wx - grid.origin[0]) / grid.cell_size))
                    row = int(np.floor((wy - grid.origin[1]) / grid.cell_size))
                    if not (0 <= row < grid.shape[0] and 0 <= col < grid.shape[1]):
                        continue
                    values = [255.0 * layer[row, col] for layer in layers]
                    if uncertainty is not None:
                        values.append(uncertainty[row, col])
                    image[:, i, j] = np.maximum(image[:, i, j], values)
    if uncertainty is not None:
        image[-1] = np.round(255 * image[-1])
    return image.astype(np.uint8)


@pytest.mark.parametrize("uncertainty", [False, True])
def test_crops_equal_their_definition_at_random_poses(uncertainty):
    rng = np.random.default_rng(3)
    grid = MapGrid.covering((0.0, 0.0), (4.0, 3.0), 0.05)
    config = EgoMapConfig(local_size=1.2, global_size=3.5, pixels=9, uncertainty=uncertainty)
    maps = EgoMaps(config, grid)
    for _ in range(4):
        explored = rng.random(grid.shape) < 0.7
        occupied = rng.random(grid.shape) < 0.2
        target = rng.random(grid.shape) < 0.05
        values = rng.random(grid.shape).astype(np.float32)
        pose = (rng.uniform(-0.5, 4.5), rng.uniform(-0.5, 3.5), rng.uniform(-np.pi, np.pi))
        crops = maps(pose, explored, occupied, target, values if uncertainty else None)
        layers = [explored & ~occupied, occupied, target]
        shown = np.where(explored, values, 0.0) if uncertainty else None
        for name, size in (("local", config.local_size), ("global", config.global_size)):
            np.testing.assert_array_equal(
                crops[name],
                _reference_crop(pose, layers, grid, size, config.pixels, shown),
                err_msg=name,
            )


def _vectorised_crop(pose, layers, grid, size, pixels, uncertainty=None):
    """:func:`_reference_crop` evaluated with numpy over the whole lattice at once (the same
    float64 operations in the same order), for crops too large to loop over in Python."""
    x, y, yaw = pose
    pixel = size / pixels
    sub = max(int(np.ceil(pixel / grid.cell_size)), 1)
    fine = (np.arange(pixels * sub) + 0.5) * (pixel / sub) - size / 2
    forward, right = -fine[:, None], fine[None, :]
    wx = x + forward * np.cos(yaw) + right * np.sin(yaw)
    wy = y + forward * np.sin(yaw) - right * np.cos(yaw)
    col = np.floor((wx - grid.origin[0]) / grid.cell_size)
    row = np.floor((wy - grid.origin[1]) / grid.cell_size)
    inside = (col >= 0) & (col < grid.shape[1]) & (row >= 0) & (row < grid.shape[0])
    row, col = np.where(inside, row, 0).astype(int), np.where(inside, col, 0).astype(int)
    stacked = [255 * layer.astype(np.float64) for layer in layers]
    if uncertainty is not None:
        stacked.append(uncertainty.astype(np.float64))
    image = np.stack([np.where(inside, values[row, col], 0.0) for values in stacked])
    image = image.reshape(len(stacked), pixels, sub, pixels, sub).max(axis=(2, 4))
    if uncertainty is not None:
        image[-1] = np.round(255 * image[-1].astype(np.float32))
    return image.astype(np.uint8)


@pytest.mark.parametrize("pixels", [32, 128])
def test_shipped_crop_sizes_equal_their_definition(pixels):
    """The paper's 3 m and 15 m crops at 32 and 128 px on an apartment-sized 5 cm grid (up to
    10 × 10 samples per pixel), at poses inside it, near its rim and off it."""
    rng = np.random.default_rng(pixels)
    grid = MapGrid((-0.55, -0.55), 0.05, (214, 215))
    config = EgoMapConfig(pixels=pixels, uncertainty=True)
    maps = EgoMaps(config, grid)
    for x, y in ((5.0, 5.0), (-0.5, 10.1), (12.0, -3.0)):
        explored = rng.random(grid.shape) < 0.7
        occupied = rng.random(grid.shape) < 0.2
        target = rng.random(grid.shape) < 0.01
        values = rng.random(grid.shape).astype(np.float32)
        pose = (x, y, rng.uniform(-np.pi, np.pi))
        crops = maps(pose, explored, occupied, target, values)
        layers = [explored & ~occupied, occupied, target]
        shown = np.where(explored, values, np.float32(0.0))
        for name, size in (("local", config.local_size), ("global", config.global_size)):
            np.testing.assert_array_equal(
                crops[name],
                _vectorised_crop(pose, layers, grid, size, pixels, shown),
                err_msg=f"{name} at {pose}",
            )


def test_the_accepted_target_layer_shows_only_what_the_found_rule_accepts():
    """With ground truth every target cell is accepted, so both layers give the same crops; with
    a learned model's weighted average the accepted layer is a subset of the mapped one."""
    import gymnasium as gym

    for method, perception, same in (
        ("ground_truth", "gt", True),
        ("weighted_averaging", "seg_rgbd", False),
    ):
        envs = [
            gym.make(
                "objnav_env:ObjNav-v0",
                split="val",
                perception=perception,
                method=method,
                observation="ego_maps",
                ego_maps={"pixels": 16, "target_layer": layer},
            )
            for layer in ("mapped", "accepted")
        ]
        observations = [env.reset(seed=3)[0] for env in envs]
        differed = False
        rng = np.random.default_rng(0)
        for _ in range(50):
            action = rng.uniform(-1, 1, 2).astype(np.float32)
            observations = [env.step(action)[0] for env in envs]
            mapped, accepted = (o["global"][2] > 0 for o in observations)
            assert not (accepted & ~mapped).any()
            for key in ("local", "global"):
                np.testing.assert_array_equal(observations[0][key][:2], observations[1][key][:2])
            differed |= not np.array_equal(mapped, accepted)
        assert differed is not same, method
        for env in envs:
            env.close()
