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
#: BGR fill colour per furniture category (saturated, against the pastel rooms).
CATEGORY_COLORS: dict[str, tuple[int, int, int]] = {
    "chair": (180, 119, 31),
    "bed": (14, 127, 255),
    "plant": (44, 160, 44),
    "toilet": (189, 103, 148),
    "tv_monitor": (207, 190, 23),
    "sofa": (75, 86, 140),
    "table": (194, 119, 227),
    "cabinet": (127, 127, 127),
    "shelf": (34, 189, 188),
    "sink": (128, 0, 0),
    "bathtub": (128, 128, 0),
    "counter": (11, 134, 184),
    "desk": (0, 0, 128),
    "lamp": (0, 215, 255),
}
TARGETS_BGR = (40, 40, 200)
OTHER_BGR = (90, 90, 90)
WALL_BGR = (30, 30, 30)
DOORWAY_BGR = (0, 140, 255)
DOOR_FRAME_BGR = (30, 90, 160)
FREE_BGR = (120, 200, 120)
TEXT_BGR = (40, 40, 40)
FONT = cv2.FONT_HERSHEY_SIMPLEX


def draw_topdown(
    scene: Scene,
    px_per_m: float = 60.0,
    show_free: bool = False,
    robot_radius: float = 0.18,
    legend: bool = True,
) -> np.ndarray:
    """Draw the scene from above: rooms filled by type and named, walls, doorways, and the
    furniture footprints filled by category (goal categories outlined red, a line to each
    object's front).

    Args:
        scene: the scene.
        px_per_m: image scale, pixels per metre.
        show_free: tint the walkable cells of :func:`free_space_grid`.
        robot_radius: robot radius for ``show_free``, metres.
        legend: add a title strip above (scene, area, rooms) and a panel on the right that
            names the colours and marks (:func:`draw_legend`).

    Returns:
        BGR uint8 image, +y up.
    """
    x0, y0, x1, y1 = scene_bounds(scene, margin=0.5)
    w, h = int((x1 - x0) * px_per_m), int((y1 - y0) * px_per_m)
    img = np.full((h, w, 3), 255, np.uint8)

    def px(x: float, y: float) -> tuple[int, int]:
        return int(round((x - x0) * px_per_m)), int(round((y1 - y) * px_per_m))

    for room in scene.rooms:
        b = room.bounds
        cv2.rectangle(
            img,
            px(b[0], b[3]),
            px(b[2], b[1]),
            ROOM_COLORS.get(room.room_type, (230, 230, 230)),
            -1,
        )
    if show_free:
        grid = free_space_grid(scene, robot_radius=robot_radius)
        rows, cols = np.nonzero(grid.free)
        for r, c in zip(rows, cols):
            cx = grid.origin[0] + (c + 0.5) * grid.cell
            cy = grid.origin[1] + (r + 0.5) * grid.cell
            cv2.circle(img, px(cx, cy), 1, FREE_BGR, -1)
    for wall in scene.walls:
        r = wall_rect(wall)
        cv2.rectangle(img, px(r[0], r[3]), px(r[2], r[1]), WALL_BGR, -1)
    for d in scene.doorways:
        cv2.circle(img, px(*d.center), max(2, int(0.08 * px_per_m)), DOORWAY_BGR, -1)
    for obj in scene.objects:
        c, s = np.cos(obj.yaw), np.sin(obj.yaw)
        hx, hy = obj.size[0] / 2, obj.size[1] / 2
        corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]) @ np.array(
            [[c, s], [-s, c]]
        )
        corners += obj.position[:2]
        poly = np.array([px(*p) for p in corners], np.int32)
        if obj.category == "door_frame":
            cv2.polylines(img, [poly], True, DOOR_FRAME_BGR, 2)
            continue
        color = TARGETS_BGR if obj.category in TARGET_CATEGORIES else OTHER_BGR
        cv2.fillPoly(img, [poly], CATEGORY_COLORS.get(obj.category, OTHER_BGR))
        cv2.polylines(img, [poly], True, color, 2)
        front = np.array(obj.position[:2]) + np.array([-s, c]) * hy
        cv2.line(img, px(*obj.position[:2]), px(*front), (255, 255, 255), 2)
    scale = 0.6 * px_per_m / 60.0
    for room in scene.rooms:  # names last, boxed: furniture never hides them
        b = room.bounds
        left, top = px(b[0], b[3])
        _label(img, room.room_type.replace("_", " "), (left + 5, top + 5), scale, px(b[2], b[1])[0])
    if not legend:
        return img
    categories = {o.category for o in scene.objects if o.category != "door_frame"}
    panel = draw_legend(categories, img.shape[0], px_per_m, show_free)
    if panel.shape[0] > img.shape[0]:
        img = np.pad(img, ((0, panel.shape[0] - img.shape[0]), (0, 0), (0, 0)), constant_values=255)
    panel = np.pad(panel, ((0, img.shape[0] - panel.shape[0]), (0, 0), (0, 0)), constant_values=255)
    img = np.concatenate([img, panel], axis=1)
    title = (
        f"{scene.name}: {scene.area:.1f} square metres, {len(scene.rooms)} rooms, seen from above"
    )
    header = np.full((int(round(36 * px_per_m / 60.0)), img.shape[1], 3), 255, np.uint8)
    cv2.putText(
        header, title, (10, header.shape[0] - 10), FONT, scale * 1.1, TEXT_BGR, 2, cv2.LINE_AA
    )
    return np.concatenate([header, img], axis=0)


def _label(
    img: np.ndarray, text: str, corner: tuple[int, int], scale: float, right: int | None = None
) -> None:
    """Write ``text`` in a white box with a thin dark border, its top-left at ``corner``;
    the font shrinks (to half at most) so the box ends left of ``right``."""
    (w, h), base = cv2.getTextSize(text, FONT, scale, 1)
    if right is not None and corner[0] + w + 8 > right:
        scale = max(scale / 2, scale * (right - corner[0] - 8) / max(w, 1))
        (w, h), base = cv2.getTextSize(text, FONT, scale, 1)
    x, y = corner
    cv2.rectangle(img, (x, y), (x + w + 6, y + h + base + 4), (255, 255, 255), -1)
    cv2.rectangle(img, (x, y), (x + w + 6, y + h + base + 4), (120, 120, 120), 1)
    cv2.putText(img, text, (x + 3, y + h + 2), FONT, scale, TEXT_BGR, 1, cv2.LINE_AA)


def draw_legend(
    categories: set[str], height: int, px_per_m: float = 60.0, show_free: bool = False
) -> np.ndarray:
    """The key of :func:`draw_topdown`: the furniture categories drawn (full names, goal
    categories first and outlined red) and the marks (walls, doorways, door frames, fronts).

    Args:
        categories: the furniture categories to list.
        height: the plan's height, pixels (the panel is at least this tall).
        px_per_m: the plan's scale, pixels per metre (sets the font size).
        show_free: also explain the walkable-cell dots.

    Returns:
        BGR uint8 image.
    """
    scale = 0.6 * px_per_m / 60.0
    line = int(round(30 * px_per_m / 60.0))
    swatch = int(round(18 * px_per_m / 60.0))
    rows: list[tuple[str, str, tuple[int, int, int] | None]] = [
        ("title", "goal categories (red outline)", None)
    ]
    rows += [
        ("target", c.replace("_", " "), CATEGORY_COLORS.get(c, OTHER_BGR))
        for c in TARGET_CATEGORIES
        if c in categories
    ]
    rows.append(("title", "other furniture", None))
    others = sorted(categories - set(TARGET_CATEGORIES))
    rows += [("other", c.replace("_", " "), CATEGORY_COLORS.get(c, OTHER_BGR)) for c in others]
    rows += [
        ("title", "marks", None),
        ("wall", "wall", WALL_BGR),
        ("doorway", "doorway", DOORWAY_BGR),
        ("door_frame", "door frame", DOOR_FRAME_BGR),
        ("front", "white line: furniture front", None),
        ("scale", "1 m", None),
    ]
    if show_free:
        rows.append(("free", "walkable (robot centre)", FREE_BGR))
    width = int(round(320 * px_per_m / 60.0))
    panel = np.full((max(height, line * (len(rows) + 1)), width, 3), 255, np.uint8)
    for i, (kind, text, color) in enumerate(rows):
        y = line * (i + 1)
        x0, y0, x1, y1 = 10, y - swatch, 10 + int(1.6 * swatch), y
        if kind == "title":
            cv2.putText(panel, text, (10, y), FONT, scale * 1.1, TEXT_BGR, 2, cv2.LINE_AA)
            continue
        if kind in ("target", "other", "wall"):
            cv2.rectangle(panel, (x0, y0), (x1, y1), color, -1)
        if kind in ("target", "other"):
            outline = TARGETS_BGR if kind == "target" else OTHER_BGR
            cv2.rectangle(panel, (x0, y0), (x1, y1), outline, 2)
        elif kind in ("doorway", "free"):
            radius = swatch // 3 if kind == "doorway" else 2
            cv2.circle(panel, ((x0 + x1) // 2, (y0 + y1) // 2), radius, color, -1)
        elif kind == "door_frame":
            cv2.rectangle(panel, (x0, y0 + 3), (x1, y1 - 3), color, 2)
        elif kind == "front":
            cv2.rectangle(panel, (x0, y0), (x1, y1), OTHER_BGR, -1)
            cv2.line(
                panel, ((x0 + x1) // 2, (y0 + y1) // 2), (x1, (y0 + y1) // 2), (255, 255, 255), 2
            )
        elif kind == "scale":  # a bar one metre long
            x1 = x0 + int(round(px_per_m))
            cv2.line(panel, (x0, y - swatch // 2), (x1, y - swatch // 2), TEXT_BGR, 2)
            for end in (x0, x1):
                cv2.line(panel, (end, y0), (end, y1), TEXT_BGR, 2)
        cv2.putText(panel, text, (x1 + 8, y - 2), FONT, scale, TEXT_BGR, 1, cv2.LINE_AA)
    return panel
