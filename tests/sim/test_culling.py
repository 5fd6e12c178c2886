import numpy as np
import pytest

from objnav_env.scene.dataset.library import SceneLibrary, load_split
from objnav_env.scene.navigation.navgrid import NavGridConfig
from objnav_env.sim.culling import Frustum, VisibilityCuller, convex_hull
from objnav_env.sim.simulator import Simulator


def square(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def box(x0, y0, x1, y1, top=1.0):
    return [x0, y0, 0.0, x1, y1, top]


def looking_east(x=0.0, y=0.0, z=0.88):
    # A wide horizontal field of view so that only the wall test can hide bodies.
    return Frustum(
        (x, y, z), yaw=0.0, pitch=0.0, tan_half_h=5.0, tan_half_v=5.0, near=0.05, far=np.inf
    )


def test_convex_hull_of_box_vertices():
    corners = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0.5], [2, 0], [0, 0]], dtype=float)
    hull = convex_hull(corners)
    assert len(hull) == 4 and {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 1), (0, 1)}


def test_wall_hides_what_is_behind_it_but_not_what_is_in_front_or_above():
    # A wall from y = -3 to 3 at x = 2; bodies behind it, in front of it, and a tall one.
    wall = square(2.0, -3.0, 2.1, 3.0)
    boxes = [box(3, -0.5, 3.5, 0.5), box(1, -0.2, 1.4, 0.2), box(3, 1, 3.5, 1.5, top=3.0)]
    culler = VisibilityCuller(np.array(boxes), [wall], wall_top=2.5)
    assert culler.hidden(looking_east()).tolist() == [True, False, False]
    # A camera above the walls sees everything.
    assert not culler.hidden(looking_east(z=2.6)).any()


def test_a_gap_between_walls_keeps_bodies_seen_through_it():
    # Two wall pieces leave a 0.9 m doorway at y in [-0.45, 0.45].
    walls = [square(2.0, -3.0, 2.1, -0.45), square(2.0, 0.45, 2.1, 3.0)]
    through = box(4, -0.3, 4.5, 0.3)
    oblique = box(4.0, 0.8, 4.3, 1.1)  # seen only through the edge of the gap
    hidden_corner = box(2.3, 2.0, 2.6, 2.3)  # tucked behind the upper wall piece
    culler = VisibilityCuller(np.array([through, oblique, hidden_corner]), walls, wall_top=2.5)
    assert culler.hidden(looking_east()).tolist() == [False, False, True]


def test_crossing_walls_are_handled():
    # Two walls cross in an X in front of the camera; a body right behind the crossing.
    walls = [
        convex_hull(np.array([[1.0, -2.0], [1.1, -2.0], [3.1, 2.0], [3.0, 2.0]])),
        convex_hull(np.array([[1.0, 2.0], [1.1, 2.0], [3.1, -2.0], [3.0, -2.0]])),
    ]
    culler = VisibilityCuller(np.array([box(3.0, -0.2, 3.3, 0.2)]), walls, wall_top=2.5)
    assert culler.hidden(looking_east()).tolist() == [True]


def test_frustum_hides_bodies_behind_the_camera():
    culler = VisibilityCuller(
        np.array([box(-3, -0.5, -2, 0.5), box(2, -0.5, 3, 0.5)]), [], wall_top=0.0
    )
    narrow = Frustum((0.0, 0.0, 0.88), 0.0, 0.0, 0.5, 0.4, 0.05, np.inf)
    assert culler.hidden(narrow).tolist() == [True, False]


@pytest.mark.parametrize("split", ["val"])
def test_culled_frames_are_identical_to_full_frames(split):
    """On the largest and the smallest scene of the split, at random free poses."""
    library = SceneLibrary(None, NavGridConfig())
    scenes = sorted({e.scene for e in load_split(split).episodes})
    assets = [library.get(split, name) for name in scenes]
    areas = [a.grid.free.sum() for a in assets]
    rng = np.random.default_rng(0)
    sim = Simulator()
    try:
        for scene in (assets[int(np.argmax(areas))], assets[int(np.argmin(areas))]):
            sim.load(scene.parts, scene.scene.lighting)
            free = np.argwhere(scene.grid.free)
            hidden = 0
            for row, col in free[rng.choice(len(free), 12, replace=False)]:
                x = scene.grid.origin[0] + (col + 0.5) * scene.grid.cell_size
                y = scene.grid.origin[1] + (row + 0.5) * scene.grid.cell_size
                yaw = float(rng.uniform(-np.pi, np.pi))
                sim.culling = False
                full = sim.render(x, y, yaw)
                sim.culling = True
                culled = sim.render(x, y, yaw)
                hidden += int(sim._hidden.sum())
                for name in ("rgb", "depth", "semantic", "instance"):
                    assert np.array_equal(getattr(full, name), getattr(culled, name)), name
            assert hidden > 0  # the test exercised culling
            # Ray queries are blind to culling: the same answers with bodies hidden.
            origins = np.c_[scene.grid.origin[0] + rng.uniform(0, 8, (64, 2)), np.full(64, 0.88)]
            targets = origins + np.c_[rng.uniform(-6, 6, (64, 2)), np.full(64, -0.6)]
            sim.show_all()
            expected = sim.first_hit_instances(origins, targets)
            sim.render(x, y, yaw)
            assert sim._hidden.any()
            assert np.array_equal(sim.first_hit_instances(origins, targets), expected)
    finally:
        sim.close()
