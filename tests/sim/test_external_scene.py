"""A user's own apartment (one glb with category-named nodes) renders and navigates."""

import numpy as np
import trimesh

import objnav_env
from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.scene.dataset.library import build_assets
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.simulator import Simulator


def _write_apartment(path):
    scene = trimesh.Scene()
    floor = trimesh.creation.box((6.0, 4.0, 0.05))
    floor.apply_translation((3.0, 2.0, -0.025))
    scene.add_geometry(floor, node_name="floor", geom_name="floor")
    for index, (size, centre) in enumerate(
        [
            ((6.2, 0.1, 2.5), (3.0, -0.05)),
            ((6.2, 0.1, 2.5), (3.0, 4.05)),
            ((0.1, 4.0, 2.5), (-0.05, 2.0)),
            ((0.1, 4.0, 2.5), (6.05, 2.0)),
        ]
    ):
        wall = trimesh.creation.box(size)
        wall.apply_translation((*centre, 1.25))
        scene.add_geometry(wall, node_name=f"wall_{index}", geom_name=f"wall_{index}")
    chair = trimesh.creation.box((0.5, 0.5, 0.9))
    chair.apply_translation((4.0, 2.0, 0.45))
    scene.add_geometry(chair, node_name="chair_01", geom_name="chair_01")
    scene.export(path)


def test_glb_apartment_renders_and_navigates(tmp_path):
    path = tmp_path / "my_flat.glb"
    _write_apartment(path)
    scene = objnav_env.load_scene(path)
    assert {o.category for o in scene.objects} == {"floor", "wall", "chair"}
    assets = build_assets(scene)
    assert assets.grid.is_free((1.5, 2.0))
    assert not assets.grid.is_free((4.0, 2.0))  # inside the chair
    chair = next(o for o in scene.objects if o.category == "chair")
    assert len(assets.footprints[chair.instance_id]) > 0
    sim = Simulator(CameraConfig(width=80, height=60))
    sim.load(assets.parts, scene.lighting)
    frame = sim.render(1.5, 2.0, 0.0)
    assert (frame.semantic == CATEGORY_INDEX["chair"]).sum() > 10
    chair_pixels = frame.instance == chair.instance_id
    assert np.array_equal(chair_pixels, frame.semantic == CATEGORY_INDEX["chair"])
    sim.close()


def test_imported_apartment_gives_a_playable_split(tmp_path):
    import gymnasium as gym

    from objnav_env.agents import POLICIES
    from objnav_env.pipelines.build_dataset import main

    path = tmp_path / "my_flat.glb"
    _write_apartment(path)
    main(
        [
            "--import",
            str(path),
            "--out",
            str(tmp_path / "data"),
            "--split",
            "val",
            "--episodes-per-scene",
            "3",
        ]
    )
    env = gym.make(
        "objnav_env:ObjNav-v0", split="val", dataset_dir=str(tmp_path / "data"), width=64, height=48
    )
    policy = POLICIES.build("shortest_path", env=env)
    assert len(env.unwrapped.episodes.episodes) == 3
    observation, info = env.reset(options={"episode_index": 0})
    policy.reset()
    assert info["target"] == "chair"
    for _ in range(200):
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        if terminated or truncated:
            break
    assert info["success"] == 1.0
    env.close()
