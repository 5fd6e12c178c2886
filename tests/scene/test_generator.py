"""Procedural apartments: layout bounds, doors, collisions, walkability, determinism."""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from objnav_env.core.categories import CATEGORIES, ROOM_TYPES, TARGET_CATEGORIES
from objnav_env.pipelines.draw_apartment import main
from objnav_env.scene.furniture.catalog import (
    DOOR_JAMB_WIDTH,
    size_bounds,
    variant_count,
)
from objnav_env.scene.generation.config import GeneratorConfig
from objnav_env.scene.generation.generator import generate_apartment
from objnav_env.scene.navigation.freespace import footprint, free_space_grid, wall_rect
from objnav_env.scene.spec import TEXTURES, Scene

CFG = GeneratorConfig()
SEEDS = range(20)
TOL = 1e-3


@pytest.fixture(scope="module")
def scenes() -> list[Scene]:
    return [generate_apartment(s) for s in SEEDS]


def _overlap(a: tuple[float, ...], b: tuple[float, ...], gap: float = 0.0) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _rect_distance(rect: tuple[float, ...], p: tuple[float, float]) -> float:
    dx = max(rect[0] - p[0], 0.0, p[0] - rect[2])
    dy = max(rect[1] - p[1], 0.0, p[1] - rect[3])
    return float(np.hypot(dx, dy))


def check_layout(scene: Scene, cfg: GeneratorConfig) -> None:
    assert cfg.min_rooms <= len(scene.rooms) <= cfg.max_rooms
    assert cfg.min_area - TOL <= scene.area <= cfg.max_area + TOL
    types = [r.room_type for r in scene.rooms]
    assert set(types) <= set(ROOM_TYPES)
    assert types.count("living_room") == 1
    assert "bedroom" in types and "bathroom" in types
    if len(types) >= 4:
        assert "kitchen" in types
    for r in scene.rooms:
        w, h = r.bounds[2] - r.bounds[0], r.bounds[3] - r.bounds[1]
        need = cfg.hallway_width[0] if r.room_type == "hallway" else cfg.min_room_side
        assert min(w, h) >= need - TOL
    for a, b in itertools.combinations(scene.rooms, 2):
        assert not _overlap(a.bounds, b.bounds, -TOL)
    walls = [wall_rect(w) for w in scene.walls]
    for r in scene.rooms:  # walls do not intrude into room floors
        assert not any(_overlap(r.bounds, w, -TOL) for w in walls)


def check_doors(scene: Scene, cfg: GeneratorConfig) -> None:
    n = len(scene.rooms)
    assert len(scene.doorways) >= n - 1
    adj: dict[int, set[int]] = {i: set() for i in range(n)}
    walls = [wall_rect(w) for w in scene.walls]
    frames = scene.objects_of("door_frame")
    assert len(frames) == len(scene.doorways)
    for d in scene.doorways:
        i, j = d.rooms
        adj[i].add(j)
        adj[j].add(i)
        assert cfg.door_width[0] - TOL <= d.width <= cfg.door_width[1] + TOL
        assert d.width >= 0.8
        # The centre lies between the two rooms, in no wall.
        for k in (i, j):
            assert _rect_distance(scene.rooms[k].bounds, d.center) <= cfg.wall_thickness / 2 + TOL
        assert not any(_rect_distance(w, d.center) < d.width / 2 - TOL for w in walls)
        frame = [
            f
            for f in frames
            if np.hypot(f.position[0] - d.center[0], f.position[1] - d.center[1]) < 1e-6
        ]
        assert len(frame) == 1
        assert frame[0].size[0] - 2 * DOOR_JAMB_WIDTH >= d.width - TOL
        assert frame[0].size[2] <= scene.wall_height
    seen, queue = {0}, deque([0])
    while queue:
        for k in adj[queue.popleft()] - seen:
            seen.add(k)
            queue.append(k)
    assert seen == set(range(n)), "door graph must connect every room"


def check_objects(scene: Scene, cfg: GeneratorConfig) -> None:
    ids = [o.instance_id for o in scene.objects]
    assert sorted(ids) == list(range(1, len(ids) + 1))
    walls = [wall_rect(w) for w in scene.walls]
    furniture = [o for o in scene.objects if o.category != "door_frame"]
    for o in scene.objects:
        assert o.category in CATEGORIES and o.category != "void"
        assert o.mesh.kind == "procedural" and 0 <= o.mesh.variant < variant_count(o.category)
        assert all(s > 0 for s in o.size) and o.position[2] == 0.0
        assert o.room is not None and 0 <= o.room < len(scene.rooms)
        assert all(0.0 <= c <= 1.0 for c in o.appearance.color) and o.appearance.texture in TEXTURES
    for o in furniture:
        (w0, w1), (d0, d1), (h0, h1) = size_bounds(o.category, o.mesh.variant)
        assert (
            w0 - TOL <= o.size[0] <= w1 + TOL
            and d0 - TOL <= o.size[1] <= d1 + TOL
            and h0 - TOL <= o.size[2] <= h1 + TOL
        )
        rect = footprint(o.position, o.yaw, o.size)
        b = scene.rooms[o.room].bounds
        assert (
            b[0] - TOL <= rect[0]
            and rect[2] <= b[2] + TOL
            and b[1] - TOL <= rect[1]
            and rect[3] <= b[3] + TOL
        )
        assert not any(_overlap(rect, w, -TOL) for w in walls)
        for d in scene.doorways:
            assert _rect_distance(rect, d.center) >= cfg.door_clear_radius - TOL
        quarter = o.yaw / (np.pi / 2)
        jitter = abs(quarter - round(quarter)) * np.pi / 2
        assert jitter < (0.13 if o.category == "chair" else 1e-3)
    for a, b in itertools.combinations(furniture, 2):
        ra, rb = footprint(a.position, a.yaw, a.size), footprint(b.position, b.yaw, b.size)
        assert not _overlap(ra, rb, -TOL), (a, b)


#: Categories always placed with their back against a wall (counter islands excepted).
WALL_BACKED = ("bed", "sofa", "toilet", "sink", "cabinet", "shelf", "desk", "tv_monitor", "counter")


def check_facing(scene: Scene) -> None:
    """Wall-backed objects touch a wall with their back (-y) and face into the room (+y)."""
    for o in scene.objects:
        if o.category not in WALL_BACKED or (o.category == "counter" and o.mesh.variant == 1):
            continue
        front = np.array([-np.sin(o.yaw), np.cos(o.yaw)])
        back = np.array(o.position[:2]) - front * o.size[1] / 2
        b = scene.rooms[o.room].bounds
        # distance from the back edge's midpoint to each wall, and that wall's inward normal
        walls = [
            (back[1] - b[1], (0, 1)),
            (b[2] - back[0], (-1, 0)),
            (b[3] - back[1], (0, -1)),
            (back[0] - b[0], (1, 0)),
        ]
        dist, inward = min(walls, key=lambda w: w[0])
        assert dist < 0.06, (o.category, o.position, o.yaw)
        assert np.dot(front, inward) > 0.99, (o.category, o.position, o.yaw)


def check_walkable(scene: Scene, cfg: GeneratorConfig) -> None:
    grid = free_space_grid(scene, cfg.robot_radius, cfg.clearance_margin, cfg.grid_cell)
    labels, count = grid.labels()
    assert count == 1, f"free space has {count} components"
    for r in scene.rooms:
        assert grid.any_free(r.bounds), r
    for d in scene.doorways:
        assert grid.free[grid.cell_of(*d.center)]
    for o in scene.objects:
        if o.category != "door_frame":
            assert grid.free_near(footprint(o.position, o.yaw, o.size), cfg.approach_distance), o


def check_scene(scene: Scene, cfg: GeneratorConfig = CFG) -> None:
    check_layout(scene, cfg)
    check_doors(scene, cfg)
    check_objects(scene, cfg)
    check_facing(scene)
    check_walkable(scene, cfg)


@pytest.mark.parametrize("index", range(len(SEEDS)))
def test_generated_apartment_is_valid(scenes: list[Scene], index: int) -> None:
    check_scene(scenes[index])


def test_room_count_grows_with_area(scenes: list[Scene]) -> None:
    areas = np.array([s.area for s in scenes])
    rooms = np.array([len(s.rooms) for s in scenes])
    assert np.corrcoef(areas, rooms)[0, 1] > 0.5


def test_target_categories_are_common(scenes: list[Scene]) -> None:
    present = np.array([[bool(s.objects_of(c)) for c in TARGET_CATEGORIES] for s in scenes])
    assert (present.sum(axis=1) >= 4).mean() >= 0.8
    assert (present.mean(axis=0) >= 0.5).all(), dict(zip(TARGET_CATEGORIES, present.mean(axis=0)))


def test_appearance_varies(scenes: list[Scene]) -> None:
    for category in ("chair", "plant", "sofa"):
        colors = {o.appearance.color for s in scenes for o in s.objects_of(category)}
        assert len(colors) >= 5
    lights = {s.lighting for s in scenes}
    assert len(lights) == len(scenes)
    for s in scenes:
        assert (
            0.4 <= s.lighting.ambient <= 0.8
            and 0.2 <= s.lighting.diffuse <= 0.5
            and 0 <= s.lighting.specular <= 0.2
        )


def test_deterministic() -> None:
    assert generate_apartment(7) == generate_apartment(7)
    assert generate_apartment(7) != generate_apartment(8)
    assert generate_apartment(7, name="x").name == "x"


def test_generation_is_fast() -> None:
    start = time.perf_counter()
    for s in range(100, 105):
        generate_apartment(s)
    assert (time.perf_counter() - start) / 5 < 1.0


@pytest.mark.parametrize(
    "cfg",
    [
        GeneratorConfig(min_area=40, max_area=45, min_rooms=3, max_rooms=3),
        GeneratorConfig(min_area=140, max_area=150, min_rooms=7, max_rooms=8),
        GeneratorConfig(wall_thickness=0.2, door_width=(1.0, 1.0), wall_height=2.8),
    ],
)
def test_custom_configs(cfg: GeneratorConfig) -> None:
    for seed in range(3):
        check_scene(generate_apartment(seed, config=cfg), cfg)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_area": 100.0, "max_area": 50.0},
        {"min_rooms": 0},
        {"min_rooms": 5, "max_rooms": 4},
        {"wall_thickness": -0.1},
        {"door_width": (0.5, 0.6)},
        {"door_width": (1.1, 0.9)},
        {"door_height": (2.0, 3.0)},
        {"max_area": 12.0, "min_area": 10.0},
        {"extra_door_prob": 1.5},
        {"extra_room_types": (("garage", 1.0),)},
        {"min_room_side": 1.0},
    ],
)
def test_bad_config_raises(kwargs: dict) -> None:
    with pytest.raises(ValueError, match="GeneratorConfig"):
        GeneratorConfig(**kwargs)


def test_config_is_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        CFG.min_area = 1.0  # type: ignore[misc]


def test_cli_writes_png(tmp_path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "apt.png"
    main(["--seed", "3", "--out", str(out), "--free"])
    assert out.stat().st_size > 1000


@settings(max_examples=15, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_any_seed_gives_valid_apartment(seed: int) -> None:
    check_scene(generate_apartment(seed))


def test_scene_file_round_trip(scenes: list[Scene]) -> None:
    """Generated scenes pass the scene-file validation and survive its 4-decimal rounding."""
    import json

    from objnav_env.scene.io.scenes import scene_from_dict, scene_to_dict

    for scene in scenes[:5]:
        assert scene_from_dict(json.loads(json.dumps(scene_to_dict(scene)))) == scene


@settings(max_examples=4, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_any_seed_gives_solvable_episodes(seed: int) -> None:
    """Episodes sampled in any generated apartment pass the checks the env runs before an episode."""
    from objnav_env.pipelines.build_dataset import BuildConfig, scene_episodes
    from objnav_env.scene.dataset.episodes import EpisodeSet
    from objnav_env.scene.dataset.fields import goal_distance_field
    from objnav_env.scene.dataset.library import build_assets
    from objnav_env.scene.dataset.verify import check_episode

    scene = generate_apartment(seed)
    goals, episodes = scene_episodes(scene, 3, seed, BuildConfig(scenes={}, episodes={}))
    assert len(episodes) == 3
    episode_set = EpisodeSet("val", {scene.name: goals}, tuple(episodes))
    assets = build_assets(scene)
    for index, episode in enumerate(episodes):
        field = goal_distance_field(assets.grid, episode_set.goals_of(episode))
        check_episode(episode, index, episode_set, assets, field)
