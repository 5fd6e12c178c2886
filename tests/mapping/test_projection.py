import numpy as np
import pytest

from helpers import two_room_parts, two_room_scene
from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.mapping.geometry import GeometryMap
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods import METHODS
from objnav_env.mapping.projection import Projector
from objnav_env.perception import PERCEPTIONS
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.simulator import Simulator


@pytest.fixture(scope="module")
def world():
    simulator = Simulator(CameraConfig(width=160, height=120))
    simulator.load(two_room_parts(), two_room_scene().lighting)
    grid = MapGrid.covering((-0.5, -0.5), (8.5, 4.5), 0.05)
    yield simulator, grid
    simulator.close()


def test_projected_box_lands_on_its_footprint(world):
    sim, grid = world
    projector = Projector(grid, sim.intrinsics)
    frame = sim.render(1.0, 2.0, 0.0)
    cells = projector.gather(
        projector.project(frame.depth, frame.pose), PERCEPTIONS.build("gt")(frame)
    )
    assert len(np.unique(cells.cells)) == len(cells.cells)
    rows, cols = np.divmod(cells.cells, grid.shape[1])
    x = grid.origin[0] + (cols + 0.5) * grid.cell_size
    y = grid.origin[1] + (rows + 0.5) * grid.cell_size
    sofa = cells.labels == CATEGORY_INDEX["sofa"]
    assert sofa.sum() > 20
    # The box spans x in [2.6, 3.4], y in [1.75, 2.25], height 0.7 m.
    assert x[sofa].min() >= 2.6 - 0.06 and x[sofa].max() <= 3.4 + 0.06
    assert y[sofa].min() >= 1.75 - 0.06 and y[sofa].max() <= 2.25 + 0.06
    assert cells.height[sofa].max() == pytest.approx(0.7, abs=0.03)
    floor = cells.labels == CATEGORY_INDEX["floor"]
    assert np.abs(cells.height[floor]).max() < 0.03
    assert cells.distance.min() >= 0.5 * np.cos(np.deg2rad(60))


def test_points_above_camera_are_dropped(world):
    sim, grid = world
    projector = Projector(grid, sim.intrinsics)
    frame = sim.render(4.5, 2.0, np.pi)  # facing the left wall, 4.5 m away
    cells = projector.project(frame.depth, frame.pose)
    assert cells.height.max() <= 0.88 + 0.1 + 1e-4


def test_ground_truth_method_and_geometry(world):
    sim, grid = world
    projector = Projector(grid, sim.intrinsics)
    method_map = METHODS.build("ground_truth")
    method_map.reset(grid, CATEGORY_INDEX["sofa"])
    geometry = GeometryMap(grid)
    assert not method_map.found((2.0, 2.0), 1.0)
    for x in (1.0, 1.5):
        frame = sim.render(x, 2.0, 0.0)
        cells = projector.gather(
            projector.project(frame.depth, frame.pose), PERCEPTIONS.build("gt")(frame)
        )
        method_map.update(cells)
        geometry.update(cells)
    assert method_map.target_mask().sum() > 20
    assert method_map.uncertainty() is None
    assert method_map.found((2.0, 2.0), 1.0)  # the box face is 0.6 m away
    assert not method_map.found((1.0, 2.0), 1.0)
    assert (geometry.occupied & method_map.target_mask()).sum() == method_map.target_mask().sum()
    assert geometry.explored.sum() > geometry.occupied.sum()


def test_the_released_height_cut_drops_the_cells_whose_top_is_too_high(world):
    """``height_cut="cells"`` (the released code) picks each cell's highest point before the
    cut, so wall cells (their top above camera + 0.1 m) drop out; ours keeps the wall's lower
    points there. Every cell both keep is the same observation."""
    from objnav_env.mapping.projection import ProjectionConfig

    sim, grid = world
    frame = sim.render(4.5, 2.0, np.pi)  # facing the left wall
    ours = Projector(grid, sim.intrinsics).project(frame.depth, frame.pose)
    released = Projector(grid, sim.intrinsics, ProjectionConfig(height_cut="cells")).project(
        frame.depth, frame.pose
    )
    assert set(released.cells) < set(ours.cells)
    dropped = np.setdiff1d(ours.cells, released.cells)
    assert dropped.size > 20  # the wall's cells: seen up to the ceiling
    kept = np.isin(ours.cells, released.cells)
    assert np.array_equal(ours.height[kept], released.height)
    assert released.height.max() <= 0.88 + 0.1 + 1e-4
    with pytest.raises(ValueError, match="height_cut"):
        ProjectionConfig(height_cut="pixels")


def _numpy_top_points(
    projector: Projector, depth: np.ndarray, pose, ties: str = "last"
) -> tuple[np.ndarray, ...]:
    """The projection evaluated with numpy (the formulas of ``Projector.project``'s docstring,
    vectorised): (cells, height, distance, pixel) of each cell's highest point, ties to the
    largest pixel (``ties="last"``) or the smallest (``"first"``)."""
    from objnav_env.core.frame import camera_axes

    grid = projector.grid
    d = depth.ravel()
    valid = np.flatnonzero(d > 0)
    d = d[valid].astype(np.float64)
    right, down, forward = camera_axes(pose.yaw, pose.pitch)
    x, y = projector._ray_x[valid] * d, projector._ray_y[valid] * d
    dx = x * right[0] + y * down[0] + d * forward[0]
    dy = x * right[1] + y * down[1] + d * forward[1]
    z = pose.position[2] + y * down[2] + d * forward[2]
    col = np.floor((dx + (pose.position[0] - grid.origin[0])) / grid.cell_size)
    row = np.floor((dy + (pose.position[1] - grid.origin[1])) / grid.cell_size)
    keep = (row >= 0) & (row < grid.shape[0]) & (col >= 0) & (col < grid.shape[1])
    keep &= z <= pose.position[2] + projector.config.max_height_above_camera
    cells = (row * grid.shape[1] + col)[keep].astype(np.int64)
    height, pixel = z[keep].astype(np.float32), valid[keep]
    distance = np.hypot(dx[keep], dy[keep]).astype(np.float32)
    # highest point per cell, ties to the largest (or smallest) pixel; cells ascending
    order = np.lexsort((pixel if ties == "last" else -pixel, height, cells))
    last = np.ones(len(order), bool)
    last[:-1] = cells[order][1:] != cells[order][:-1]
    chosen = order[last]
    return cells[chosen], height[chosen], distance[chosen], pixel[chosen]


def test_projection_equals_its_numpy_evaluation_bit_for_bit(world):
    """The compiled pass against the same formulas in numpy, on real frames with noisy depth and
    invalid pixels (0, negative, NaN), a camera off the grid, and a constant depth, whose points
    of one image row share one height (ties in every cell they share)."""
    sim, grid = world
    projector = Projector(grid, sim.intrinsics)
    rng = np.random.default_rng(0)
    poses = ((1.0, 2.0, 0.0), (4.5, 2.0, np.pi), (6.0, 1.0, 2.0), (-3.0, 9.0, -0.7), (2, 2, 0.3))
    for index, (x, y, yaw) in enumerate(poses):
        frame = sim.render(x, y, yaw)
        depth = frame.depth * rng.uniform(0.6, 1.4, frame.depth.shape).astype(np.float32)
        depth[rng.random(depth.shape) < 0.05] = np.nan
        depth[rng.random(depth.shape) < 0.05] = -1.0
        if index == len(poses) - 1:
            depth = np.full(frame.depth.shape, 2.0, np.float32)
        ours = projector.project(depth, frame.pose)
        for name, expected in zip(
            ("cells", "height", "distance", "pixel"),
            _numpy_top_points(projector, depth, frame.pose),
            strict=True,
        ):
            np.testing.assert_array_equal(getattr(ours, name), expected, err_msg=name)
            assert getattr(ours, name).dtype == expected.dtype, name


@pytest.mark.parametrize("ties", ["last", "first"])
def test_each_tie_rule_equals_its_numpy_evaluation(world, ties):
    """A flat floor and a constant depth (every point of an image row shares one height, so
    every cell has ties): each rule keeps its own pixel, the same cells and heights."""
    from objnav_env.mapping.projection import ProjectionConfig

    sim, grid = world
    projector = Projector(grid, sim.intrinsics, ProjectionConfig(ties=ties))
    for x, y, yaw in ((1.0, 2.0, 0.0), (2.0, 2.0, 0.3)):
        frame = sim.render(x, y, yaw)
        for depth in (frame.depth, np.full(frame.depth.shape, 2.0, np.float32)):
            ours = projector.project(depth, frame.pose)
            expected = _numpy_top_points(projector, depth, frame.pose, ties)
            for name, value in zip(("cells", "height", "distance", "pixel"), expected, strict=True):
                np.testing.assert_array_equal(getattr(ours, name), value, err_msg=name)
    last = Projector(grid, sim.intrinsics).project(depth, frame.pose)
    first = Projector(grid, sim.intrinsics, ProjectionConfig(ties="first")).project(
        depth, frame.pose
    )
    assert (first.pixel <= last.pixel).all() and (first.pixel < last.pixel).any()


def test_an_unknown_tie_rule_is_refused():
    from objnav_env.mapping.projection import ProjectionConfig

    with pytest.raises(ValueError, match="ties"):
        ProjectionConfig(ties="middle")
