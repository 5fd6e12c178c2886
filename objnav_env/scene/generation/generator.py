"""Seeded procedural apartment generator.

``generate_apartment(seed)`` builds a :class:`~objnav_env.scene.spec.Scene`: a
rectangular footprint split into axis-aligned rooms (:mod:`.layout`), doorways
forming a connected door graph, wall segments with door gaps, a door frame at
every doorway, furniture placed from room-type priors (:mod:`.placement`,
:mod:`.priors`) and randomised appearance and lighting (:mod:`.appearance`).
World frame: x/y in metres, z up, floor at z = 0, yaw radians CCW from +x.
Furniture faces local +y (see :mod:`.furniture`), so an object with its back to a
wall faces into the room.

Run ``python -m objnav_env.pipelines.draw_apartment --seed 3 --out /tmp/apt.png`` for a
top-down picture of one apartment.
"""

from __future__ import annotations

import numpy as np

from objnav_env.scene.furniture.catalog import variant_count
from objnav_env.scene.generation import appearance as app
from objnav_env.scene.generation.config import GeneratorConfig
from objnav_env.scene.generation.layout import (
    Plan,
    make_plan,
    room_bounds,
    wall_segments,
)
from objnav_env.scene.generation.placement import Placement, place_furniture
from objnav_env.scene.navigation.freespace import (
    FreeSpaceGrid,
    object_obstacles,
    wall_rect,
)
from objnav_env.scene.spec import Doorway, MeshRef, ObjectSpec, Room, Scene, Wall


def _doorways(plan: Plan) -> tuple[Doorway, ...]:
    return tuple(Doorway((d.adj.a, d.adj.b), d.center, d.width, d.adj.axis) for d in plan.doors)


def _door_frames(plan: Plan, cfg: GeneratorConfig, rng: np.random.Generator) -> list[ObjectSpec]:
    out = []
    depth = round(cfg.wall_thickness + 0.04, 3)
    for d in plan.doors:
        size = (round(d.gap, 4), depth, round(float(rng.uniform(*cfg.door_height)), 3))
        variant = int(rng.integers(variant_count("door_frame")))
        mesh = MeshRef("procedural", variant=variant, seed=int(rng.integers(0, 2**31 - 1)))
        yaw = 0.0 if d.adj.axis == "x" else 1.5708  # pi/2 to the 4 decimals of scene files
        out.append(
            ObjectSpec(
                0,
                "door_frame",
                (d.center[0], d.center[1], 0.0),
                yaw,
                size,
                mesh,
                app.object_appearance("door_frame", rng),
                d.adj.a,
            )
        )
    return out


def _furniture(placements: list[Placement], rng: np.random.Generator) -> list[ObjectSpec]:
    return [
        ObjectSpec(
            0,
            p.category,
            (p.x, p.y, 0.0),
            p.yaw,
            p.size,
            MeshRef("procedural", p.variant, p.seed),
            app.object_appearance(p.category, rng),
            p.room,
        )
        for p in placements
    ]


def generate_apartment(
    seed: int, name: str | None = None, config: GeneratorConfig = GeneratorConfig()
) -> Scene:
    """Generate one apartment.

    Args:
        seed: the only source of randomness; same seed and config give an equal Scene.
        name: scene name (default ``apt_<seed>``).
        config: generator settings.

    Returns:
        The scene: rooms, walls, doorways, door frames and furniture (instance ids
        1..N), lighting.

    Raises:
        RuntimeError: if no floor plan satisfying ``config`` is found.
    """
    cfg = config
    plan_rng, place_rng, look_rng = np.random.default_rng(seed).spawn(3)
    plan = make_plan(cfg, plan_rng)
    t = cfg.wall_thickness
    bounds = [room_bounds(c, t) for c in plan.cells]
    walls = tuple(
        Wall(s, e, t, cfg.wall_height, app.wall_appearance(look_rng))
        for s, e in wall_segments(plan, t)
    )
    frames = _door_frames(plan, cfg, look_rng)
    grid = FreeSpaceGrid.empty(
        (-t / 2, -t / 2, plan.width + t / 2, plan.height + t / 2),
        cfg.grid_cell,
        cfg.robot_radius + cfg.clearance_margin,
    )
    for w in walls:
        grid.add(wall_rect(w))
    for f in frames:
        for rect in object_obstacles(f):
            grid.add(rect)
    placements = place_furniture(plan, bounds, grid, cfg, place_rng)
    objects = [*frames, *_furniture(placements, look_rng)]
    objects = [
        ObjectSpec(i + 1, o.category, o.position, o.yaw, o.size, o.mesh, o.appearance, o.room)
        for i, o in enumerate(objects)
    ]
    rooms = tuple(Room(rt, b, app.floor_appearance(look_rng)) for rt, b in zip(plan.types, bounds))
    return Scene(
        name=name if name is not None else f"apt_{seed}",
        seed=int(seed),
        wall_height=cfg.wall_height,
        rooms=rooms,
        walls=walls,
        doorways=_doorways(plan),
        objects=tuple(objects),
        lighting=app.sample_lighting(look_rng),
    )
