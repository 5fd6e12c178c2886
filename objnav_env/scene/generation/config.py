"""Settings of the apartment generator (one frozen dataclass that every generation step reads)."""

from __future__ import annotations

from dataclasses import dataclass

from objnav_env.core.categories import ROOM_TYPES
from objnav_env.scene.furniture.catalog import DOOR_JAMB_WIDTH


@dataclass(frozen=True)
class GeneratorConfig:
    """Settings of :func:`generate_apartment` (metres, m^2, probabilities).

    Attributes:
        min_area: smallest total floor area (sum of room floors), m^2.
        max_area: largest total floor area, m^2.
        min_rooms: fewest rooms.
        max_rooms: most rooms.
        wall_height: m.
        wall_thickness: m.
        door_width: (min, max) clear opening of a doorway, m (inside the frame).
        robot_radius: m; walkable space keeps this plus ``clearance_margin`` from obstacles.
        clearance_margin: extra clearance of the walkability grid, m.
        grid_cell: cell side of the walkability grid, m.
        min_room_side: smallest floor side of a (non-hallway) room, m.
        hallway_width: (min, max) floor width of a central hallway strip, m.
        hallway_prob: probability of a central hallway when there are >= 5 rooms.
        door_height: (min, max) height of a door frame's header top, m.
        door_corner_margin: distance from a door gap to a wall corner, m.
        door_clear_radius: no furniture closer than this to a doorway centre, m.
        door_clear_depth: keep-out depth on each side of a doorway's wall, m.
        extra_door_prob: probability of one extra door closing a loop.
        furniture_gap: minimal gap between furniture and walls / other furniture, m.
        tucked_gap: minimal gap between a chair and the table / desk it belongs to, m.
        approach_distance: every object has walkable cells within this distance, m.
        placement_tries: candidate poses tried per furniture item.
        max_layout_attempts: floor plans tried before giving up.
        extra_room_types: (room type, weight) pairs for the rooms beyond the
            living room, bathroom, bedroom and kitchen.
    """

    min_area: float = 40.0
    max_area: float = 150.0
    min_rooms: int = 3
    max_rooms: int = 8
    wall_height: float = 2.5
    wall_thickness: float = 0.1
    door_width: tuple[float, float] = (0.9, 1.1)
    robot_radius: float = 0.18
    clearance_margin: float = 0.05
    grid_cell: float = 0.05
    min_room_side: float = 2.2
    hallway_width: tuple[float, float] = (1.3, 1.8)
    hallway_prob: float = 0.5
    door_height: tuple[float, float] = (2.05, 2.2)
    door_corner_margin: float = 0.15
    door_clear_radius: float = 0.6
    door_clear_depth: float = 0.75
    extra_door_prob: float = 0.3
    furniture_gap: float = 0.03
    tucked_gap: float = 0.01
    approach_distance: float = 0.8
    placement_tries: int = 36
    max_layout_attempts: int = 200
    extra_room_types: tuple[tuple[str, float], ...] = (
        ("bedroom", 0.4),
        ("office", 0.25),
        ("dining_room", 0.2),
        ("bathroom", 0.15),
    )

    def __post_init__(self) -> None:
        def need(ok: bool, msg: str) -> None:
            if not ok:
                raise ValueError(f"GeneratorConfig: {msg}")

        positive = (
            "min_area",
            "max_area",
            "wall_height",
            "wall_thickness",
            "robot_radius",
            "grid_cell",
            "min_room_side",
        )
        for name in positive:
            need(float(getattr(self, name)) > 0, f"{name} must be > 0, got {getattr(self, name)!r}")
        need(
            self.min_area <= self.max_area,
            f"min_area ({self.min_area}) must be <= max_area ({self.max_area})",
        )
        need(
            1 <= self.min_rooms <= self.max_rooms,
            f"need 1 <= min_rooms ({self.min_rooms}) <= max_rooms ({self.max_rooms})",
        )
        for name in ("door_width", "hallway_width", "door_height"):
            lo, hi = getattr(self, name)
            need(0 < lo <= hi, f"{name} must be (min, max) with 0 < min <= max, got {(lo, hi)!r}")
        passage = 2 * (self.robot_radius + self.clearance_margin) + 2 * self.grid_cell
        need(
            self.door_width[0] >= max(0.8, passage),
            f"door_width min {self.door_width[0]} m must be >= {max(0.8, passage):.2f} m so the robot passes",
        )
        span = (
            self.door_width[1]
            + 2 * DOOR_JAMB_WIDTH
            + 2 * self.door_corner_margin
            + self.wall_thickness
        )
        need(
            self.min_room_side >= span,
            f"min_room_side {self.min_room_side} m must fit a door plus margins ({span:.2f} m)",
        )
        need(self.hallway_width[0] >= passage, f"hallway_width min must be >= {passage:.2f} m")
        need(self.door_height[1] <= self.wall_height, "door_height max must not exceed wall_height")
        for name in ("hallway_prob", "extra_door_prob"):
            need(0.0 <= getattr(self, name) <= 1.0, f"{name} must be in [0, 1]")
        need(self.furniture_gap >= 0 and self.tucked_gap >= 0, "furniture gaps must be >= 0")
        need(
            self.placement_tries >= 1 and self.max_layout_attempts >= 1,
            "tries/attempts must be >= 1",
        )
        cell_min = (self.min_room_side + self.wall_thickness) ** 2
        need(
            self.max_area >= self.min_rooms * cell_min,
            f"max_area {self.max_area} m^2 cannot hold {self.min_rooms} rooms of side {self.min_room_side} m",
        )
        need(bool(self.extra_room_types), "extra_room_types must not be empty")
        for k, v in self.extra_room_types:
            need(
                k in ROOM_TYPES and v >= 0,
                f"extra_room_types: bad entry {k!r}: {v!r}; room types: {', '.join(ROOM_TYPES)}",
            )
        need(
            sum(v for _, v in self.extra_room_types) > 0,
            "extra_room_types weights must not all be 0",
        )
