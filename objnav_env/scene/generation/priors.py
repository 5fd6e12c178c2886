"""Furniture priors per room type (a data table read by the placement code).

Each :class:`Prior` says: with probability ``prob`` place between ``count[0]`` and
``count[1]`` objects of ``category`` in the given placement ``style``. Anchored
styles (``around``, ``front``, ``opposite``, ``beside``) refer to the most recent
object of category ``anchor`` in the same room. Without an anchor, ``around`` and
``front`` rows are skipped (no desk, no desk chair) while ``opposite`` and
``beside`` fall back to ``wall``. Rows are placed in table order, so anchors come
first.

Styles (see :mod:`objnav_env.scene.generation.placement`):
    wall      back against a wall, facing into the room
    corner    back against a wall, pushed into a corner
    center    in the middle of the room (long side along the room's long side)
    around    around an anchor table, facing it (chairs)
    front     in front of an anchor (chair at a desk, coffee table at a sofa)
    opposite  on the wall the anchor faces, facing back at it (TV opposite a sofa)
    beside    next to an anchor, against the same wall (nightstand, lamp)
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Prior:
    """One row of the furniture table.

    Attributes:
        category: furniture category.
        prob: probability that this row places anything.
        count: (min, max) number of objects when it does.
        style: placement style name.
        variants: allowed shape variants (None: all).
        anchor: category the anchored styles refer to.
        min_area: the row applies only to rooms with at least this floor area, m^2.
    """

    category: str
    prob: float
    count: tuple[int, int]
    style: str
    variants: tuple[int, ...] | None = None
    anchor: str | None = None
    min_area: float = 0.0


P = Prior

ROOM_PRIORS: dict[str, tuple[Prior, ...]] = {
    "living_room": (
        P("sofa", 0.95, (1, 1), "wall"),
        P("tv_monitor", 0.85, (1, 1), "opposite", (0, 1, 3), anchor="sofa"),
        P("table", 0.5, (1, 1), "center", (0, 1, 2), min_area=20.0),
        P("chair", 1.0, (2, 4), "around", (0, 1), anchor="table"),
        P("table", 0.6, (1, 1), "front", (3,), anchor="sofa"),
        P("lamp", 0.4, (1, 1), "beside", anchor="sofa"),
        P("chair", 0.55, (1, 2), "corner", (2, 0)),
        P("plant", 0.8, (1, 3), "corner"),
        P("shelf", 0.5, (1, 1), "wall"),
        P("cabinet", 0.3, (1, 1), "wall", (0, 1)),
        P("lamp", 0.3, (1, 1), "corner"),
    ),
    "bedroom": (
        P("bed", 1.0, (1, 1), "wall"),
        P("cabinet", 0.6, (1, 2), "beside", (1,), anchor="bed"),
        P("cabinet", 0.5, (1, 1), "wall", (2,)),
        P("desk", 0.25, (1, 1), "wall"),
        P("chair", 1.0, (1, 1), "front", (0, 3), anchor="desk"),
        P("tv_monitor", 0.3, (1, 1), "opposite", anchor="bed"),
        P("chair", 0.35, (1, 1), "corner"),
        P("plant", 0.45, (1, 2), "corner"),
        P("lamp", 0.35, (1, 1), "corner"),
        P("shelf", 0.25, (1, 1), "wall"),
    ),
    "bathroom": (
        P("toilet", 1.0, (1, 1), "wall"),
        P("sink", 0.95, (1, 1), "wall"),
        P("bathtub", 0.6, (1, 1), "corner"),
        P("cabinet", 0.2, (1, 1), "wall", (0, 1)),
        P("plant", 0.25, (1, 1), "corner"),
    ),
    "kitchen": (
        P("counter", 1.0, (1, 3), "wall", (0, 2)),
        P("sink", 0.5, (1, 1), "wall", (1, 2)),
        P("counter", 0.2, (1, 1), "center", (1,)),
        P("table", 0.45, (1, 1), "center", (0, 1)),
        P("chair", 1.0, (2, 4), "around", (0, 1), anchor="table"),
        P("cabinet", 0.5, (1, 2), "wall"),
        P("plant", 0.35, (1, 1), "corner"),
        P("tv_monitor", 0.1, (1, 1), "wall", (2,)),
    ),
    "dining_room": (
        P("table", 1.0, (1, 1), "center", (0, 1, 2)),
        P("chair", 1.0, (2, 6), "around", (0, 1), anchor="table"),
        P("cabinet", 0.5, (1, 1), "wall", (0, 1)),
        P("plant", 0.55, (1, 2), "corner"),
        P("lamp", 0.3, (1, 1), "corner"),
        P("shelf", 0.3, (1, 1), "wall"),
        P("tv_monitor", 0.15, (1, 1), "wall"),
    ),
    "office": (
        P("desk", 1.0, (1, 1), "wall"),
        P("chair", 1.0, (1, 1), "front", (3, 0), anchor="desk"),
        P("tv_monitor", 0.3, (1, 1), "beside", (2,), anchor="desk"),
        P("shelf", 0.8, (1, 2), "wall"),
        P("cabinet", 0.4, (1, 1), "wall", (1,)),
        P("sofa", 0.2, (1, 1), "wall", (0, 1)),
        P("chair", 0.25, (1, 1), "corner", (2,)),
        P("plant", 0.5, (1, 2), "corner"),
        P("lamp", 0.4, (1, 1), "corner"),
    ),
    "hallway": (
        P("plant", 0.5, (1, 2), "corner"),
        P("cabinet", 0.4, (1, 1), "wall", (0, 1)),
        P("shelf", 0.3, (1, 1), "wall", (2,)),
        P("lamp", 0.2, (1, 1), "corner", (0, 1)),
        P("chair", 0.15, (1, 1), "wall", (0, 1)),
    ),
}

#: Extra rows for the living room when the apartment has no separate kitchen.
OPEN_KITCHEN: tuple[Prior, ...] = (
    P("counter", 0.9, (1, 2), "wall", (0, 2)),
    P("cabinet", 0.3, (1, 1), "wall", (0,)),
)

#: Object sizes may shrink by at most this factor (x and y) to fit a room, and never
#: below the lower end of their size range (:func:`objnav_env.scene.furniture.catalog.size_bounds`).
MIN_SHRINK = 0.85
