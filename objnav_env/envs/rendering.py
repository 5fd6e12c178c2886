"""The composite picture of ``render_mode="rgb_array"``: camera | semantics | top-down map."""

from __future__ import annotations

import cv2
import numpy as np

from objnav_env.core.categories import CATEGORIES
from objnav_env.mapping.grid import MapGrid


def category_palette() -> np.ndarray:
    """(len(CATEGORIES), 3) uint8 RGB colour per category (void black), fixed."""
    rng = np.random.default_rng(7)
    palette = rng.integers(60, 255, size=(len(CATEGORIES), 3)).astype(np.uint8)
    palette[0] = 0
    palette[CATEGORIES.index("floor")] = (110, 110, 110)
    palette[CATEGORIES.index("wall")] = (170, 170, 170)
    return palette


PALETTE = category_palette()


def colorize(semantic: np.ndarray) -> np.ndarray:
    """(H, W) category indices → (H, W, 3) uint8 RGB."""
    return PALETTE[np.clip(semantic, 0, len(PALETTE) - 1)]


def top_down(
    grid: MapGrid,
    labels: np.ndarray,
    explored: np.ndarray,
    target: int,
    agent: tuple[float, float, float],
    goal_cells: np.ndarray,
    size: int,
) -> np.ndarray:
    """A (size, size, 3) uint8 map: mapped labels, the target in red, the agent and goal outlines.

    Args:
        grid: map grid (world frame, x → columns, y → rows).
        labels: (H, W) aggregated category map.
        explored: (H, W) bool explored cells.
        target: target category index.
        agent: world (x, y, yaw) of the agent, metres / radians.
        goal_cells: (K, 2) row, col of GT goal footprints (drawn as outlines).
        size: output height and width, pixels.
    """
    image = np.full((*grid.shape, 3), 30, dtype=np.uint8)
    image[explored] = (70, 70, 70)
    mapped = labels > 0
    image[mapped] = PALETTE[labels[mapped]]
    goal = np.zeros(grid.shape, dtype=np.uint8)
    if len(goal_cells):
        goal[goal_cells[:, 0], goal_cells[:, 1]] = 1
    image[labels == target] = (255, 40, 40)
    contours, _ = cv2.findContours(goal, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(image, contours, -1, (255, 220, 0), 1)
    row = (agent[1] - grid.origin[1]) / grid.cell_size
    col = (agent[0] - grid.origin[0]) / grid.cell_size
    radius = max(2, int(0.18 / grid.cell_size))
    cv2.circle(image, (int(col), int(row)), radius, (0, 200, 255), -1)
    tip = (int(col + 2 * radius * np.cos(agent[2])), int(row + 2 * radius * np.sin(agent[2])))
    cv2.line(image, (int(col), int(row)), tip, (0, 200, 255), 1)
    image = image[::-1]  # rows grow with y: flip so +y points up
    scale = size / max(image.shape[:2])
    resized = cv2.resize(
        image,
        (max(1, int(image.shape[1] * scale)), max(1, int(image.shape[0] * scale))),
        interpolation=cv2.INTER_NEAREST,
    )
    canvas = np.zeros((size, size, 3), dtype=np.uint8)
    canvas[: resized.shape[0], : resized.shape[1]] = resized
    return canvas


def composite(rgb: np.ndarray, semantic: np.ndarray, map_image: np.ndarray) -> np.ndarray:
    """Side by side: camera RGB, colourised semantics, the map (resized to the camera height)."""
    height = rgb.shape[0]
    if map_image.shape[0] != height:
        map_image = cv2.resize(map_image, (height, height), interpolation=cv2.INTER_NEAREST)
    return np.concatenate([rgb, colorize(semantic), map_image], axis=1)
