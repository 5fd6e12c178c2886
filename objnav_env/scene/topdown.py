"""Top-down debug drawing of a scene (rooms, walls, doorways, furniture footprints)."""

from __future__ import annotations

import cv2
import numpy as np

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.scene.navigation.freespace import (
    free_space_grid,
    scene_bounds,
    wall_rect,
)
from objnav_env.scene.spec import Scene

#: BGR fill colour per room type.
ROOM_COLORS: dict[str, tuple[int, int, int]] = {
    "bedroom": (225, 200, 235),
    "bathroom": (240, 225, 170),
    "kitchen": (180, 230, 240),
    "living_room": (190, 235, 200),
    "dining_room": (200, 215, 250),
    "hallway": (215, 215, 215),
    "office": (235, 235, 190),
}
#: Short labels for furniture.
ABBREV: dict[str, str] = {
    "chair": "ch",
    "bed": "BED",
    "plant": "pl",
    "toilet": "WC",
    "tv_monitor": "TV",
    "sofa": "SOFA",
    "table": "tab",
    "cabinet": "cab",
    "shelf": "shf",
    "sink": "snk",
    "bathtub": "tub",
    "counter": "cnt",
    "desk": "desk",
    "lamp": "lmp",
    "door_frame": "",
}
TARGETS_BGR = (40, 40, 200)
OTHER_BGR = (90, 90, 90)


def draw_topdown(
    scene: Scene, px_per_m: float = 60.0, show_free: bool = False, robot_radius: float = 0.18
) -> np.ndarray:
    """Draw the scene from above.

    Args:
        scene: the scene.
        px_per_m: image scale, pixels per metre.
        show_free: tint the walkable cells of :func:`free_space_grid`.
        robot_radius: robot radius for ``show_free``, metres.

    Returns:
        BGR uint8 image, +y up.
    """
    x0, y0, x1, y1 = scene_bounds(scene, margin=0.5)
    w, h = int((x1 - x0) * px_per_m), int((y1 - y0) * px_per_m)
    img = np.full((h, w, 3), 255, np.uint8)

    def px(x: float, y: float) -> tuple[int, int]:
        return int(round((x - x0) * px_per_m)), int(round((y1 - y) * px_per_m))

    for i, room in enumerate(scene.rooms):
        b = room.bounds
        cv2.rectangle(
            img,
            px(b[0], b[3]),
            px(b[2], b[1]),
            ROOM_COLORS.get(room.room_type, (230, 230, 230)),
            -1,
        )
        cv2.putText(
            img,
            f"{i}:{room.room_type}",
            (px(b[0], b[3])[0] + 4, px(b[0], b[3])[1] + 14),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            (60, 60, 60),
            1,
        )
    if show_free:
        grid = free_space_grid(scene, robot_radius=robot_radius)
        rows, cols = np.nonzero(grid.free)
        for r, c in zip(rows, cols):
            cx = grid.origin[0] + (c + 0.5) * grid.cell
            cy = grid.origin[1] + (r + 0.5) * grid.cell
            cv2.circle(img, px(cx, cy), 1, (120, 200, 120), -1)
    for wall in scene.walls:
        r = wall_rect(wall)
        cv2.rectangle(img, px(r[0], r[3]), px(r[2], r[1]), (30, 30, 30), -1)
    for d in scene.doorways:
        cv2.circle(img, px(*d.center), max(2, int(0.08 * px_per_m)), (0, 140, 255), -1)
    for obj in scene.objects:
        c, s = np.cos(obj.yaw), np.sin(obj.yaw)
        hx, hy = obj.size[0] / 2, obj.size[1] / 2
        corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) @ np.array(
            [[c, s], [-s, c]]
        )
        corners += obj.position[:2]
        poly = np.array([px(*p) for p in corners], np.int32)
        if obj.category == "door_frame":
            cv2.polylines(img, [poly], True, (30, 90, 160), 2)
            continue
        color = TARGETS_BGR if obj.category in TARGET_CATEGORIES else OTHER_BGR
        fill = tuple(int(255 * v) for v in obj.appearance.color[::-1])
        cv2.fillPoly(img, [poly], fill)
        cv2.polylines(img, [poly], True, color, 2)
        front = np.array(obj.position[:2]) + np.array([-s, c]) * hy
        cv2.line(img, px(*obj.position[:2]), px(*front), color, 2)
        label = ABBREV.get(obj.category, obj.category[:3])
        org = px(obj.position[0] - 0.15, obj.position[1] - 0.05)
        cv2.putText(img, label, org, cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 3)
        cv2.putText(img, label, org, cv2.FONT_HERSHEY_SIMPLEX, 0.38, color, 1)
    return img
