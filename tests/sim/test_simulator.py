import numpy as np
import pytest

from helpers import two_room_parts, two_room_scene
from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.scene.dataset.library import SceneLibrary
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.simulator import Simulator


@pytest.fixture(scope="module")
def sim():
    simulator = Simulator(CameraConfig(width=80, height=60))
    simulator.load(two_room_parts(), two_room_scene().lighting)
    yield simulator
    simulator.close()


def test_frame_shapes_and_semantics(sim):
    frame = sim.render(1.0, 2.0, 0.0)
    assert frame.rgb.shape == (60, 80, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (60, 80) and frame.depth.dtype == np.float32
    labels = set(np.unique(frame.semantic).tolist())
    assert {CATEGORY_INDEX["floor"], CATEGORY_INDEX["wall"], CATEGORY_INDEX["sofa"]} <= labels
    assert set(np.unique(frame.instance).tolist()) == {0, 1}
    valid = frame.depth > 0
    assert frame.depth[valid].min() >= 0.5 and frame.depth.max() <= 5.0
    # The box (instance 1) stands 1.75 m in front of the camera (its face at x = 2.6).
    box_depth = frame.depth[(frame.instance == 1) & valid]
    assert box_depth.min() == pytest.approx(1.6 * np.cos(np.deg2rad(20)), abs=0.25)


def test_render_is_deterministic(sim):
    a, b = sim.render(2.0, 1.0, 0.7), sim.render(2.0, 1.0, 0.7)
    assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)


def test_ray_and_contact_queries(sim):
    hits = sim.first_hit_instances(
        np.array([[1.0, 2.0, 0.88], [1.0, 2.0, 0.88]]), np.array([[3.0, 2.0, 0.3], [1.0, 0.5, 0.3]])
    )
    assert hits.tolist() == [1, 0]
    assert sim.robot_contacts(3.0, 2.0, 0.18, 0.9)  # inside the box
    assert not sim.robot_contacts(1.0, 1.0, 0.18, 0.9)
    assert sim.robot_contacts(0.1, 1.0, 0.18, 0.9)  # touching the outer wall


def test_close_is_idempotent():
    simulator = Simulator(CameraConfig(width=16, height=16))
    simulator.close()
    simulator.close()
    with pytest.raises(RuntimeError, match="closed"):
        simulator.render(0, 0, 0)


def test_bad_renderer_and_camera():
    with pytest.raises(ValueError, match="tiny"):
        Simulator(renderer="opengl3")
    with pytest.raises(ValueError, match="resolution"):
        CameraConfig(width=0)


def test_egl_renderer_agrees_with_tiny_renderer():
    frames = {}
    for renderer in ("tiny", "egl"):
        try:
            simulator = Simulator(CameraConfig(width=80, height=60), renderer=renderer)
        except RuntimeError as error:  # no EGL on this machine
            pytest.skip(str(error))
        simulator.load(two_room_parts(), two_room_scene().lighting)
        frames[renderer] = simulator.render(1.0, 2.0, 0.3)
        simulator.close()
    agree = (frames["tiny"].semantic == frames["egl"].semantic).mean()
    assert agree > 0.97
    both = (frames["tiny"].depth > 0) & (frames["egl"].depth > 0)
    relative = np.abs(frames["tiny"].depth[both] / frames["egl"].depth[both] - 1.0)
    assert (
        np.median(relative) < 0.02
    )  # the two rasterisers differ by ~1 % (pixel-centre conventions)


@pytest.mark.parametrize("renderer", ["tiny", "egl"])
def test_a_reloaded_simulator_renders_like_a_fresh_one(renderer):
    # The eglRenderer plugin keeps drawing a reset scene's meshes and caches meshes by file path;
    # the simulator works around both, so switching scenes must leave nothing behind.
    library = SceneLibrary()
    first, second = library.get("val", "val_000"), library.get("val", "val_001")
    try:
        switched = Simulator(CameraConfig(width=48, height=36), renderer=renderer)
        fresh = Simulator(CameraConfig(width=48, height=36), renderer=renderer)
    except RuntimeError as error:  # no EGL on this machine
        pytest.skip(str(error))
    switched.load(first.parts, first.scene.lighting)
    switched.load(second.parts, second.scene.lighting)
    fresh.load(second.parts, second.scene.lighting)
    x, y = second.grid.origin[0] + 2.0, second.grid.origin[1] + 2.0
    for yaw in (0.0, 1.5, 3.0, -1.5):
        a, b = switched.render(x, y, yaw), fresh.render(x, y, yaw)
        assert np.array_equal(a.semantic, b.semantic) and np.array_equal(a.depth, b.depth), yaw
        assert np.array_equal(a.rgb, b.rgb), yaw
    switched.close()
    fresh.close()
