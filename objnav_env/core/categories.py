"""Semantic categories of the suite.

The category index is the value stored in ground-truth semantic maps and the
class index of ground-truth perception. Index 0 (``void``) marks pixels that hit
nothing (beyond the far plane or above the walls).
"""

from __future__ import annotations

VOID = "void"

#: The six Habitat ObjectNav target categories, in Habitat's goal-index order.
TARGET_CATEGORIES: tuple[str, ...] = ("chair", "bed", "plant", "toilet", "tv_monitor", "sofa")

#: Furniture that is never a goal but shares shapes and colours with goals.
DISTRACTOR_CATEGORIES: tuple[str, ...] = (
    "table",
    "cabinet",
    "shelf",
    "sink",
    "bathtub",
    "counter",
    "desk",
    "lamp",
)

#: Building structure.
STRUCTURE_CATEGORIES: tuple[str, ...] = ("wall", "floor", "door_frame")

#: Every category, in class-index order.
CATEGORIES: tuple[str, ...] = (
    VOID,
    *STRUCTURE_CATEGORIES,
    *TARGET_CATEGORIES,
    *DISTRACTOR_CATEGORIES,
)

CATEGORY_INDEX: dict[str, int] = {name: index for index, name in enumerate(CATEGORIES)}

#: Furniture categories (everything a generator places as an object).
FURNITURE_CATEGORIES: tuple[str, ...] = (*TARGET_CATEGORIES, *DISTRACTOR_CATEGORIES)

ROOM_TYPES: tuple[str, ...] = (
    "bedroom",
    "bathroom",
    "kitchen",
    "living_room",
    "dining_room",
    "hallway",
    "office",
)


def category_index(name: str) -> int:
    """Return the class index of a category name.

    Raises:
        ValueError: if ``name`` is not a known category; the message lists them.
    """
    try:
        return CATEGORY_INDEX[name]
    except KeyError:
        raise ValueError(f"unknown category {name!r}; known: {', '.join(CATEGORIES)}") from None


def goal_index(name: str) -> int:
    """Return the ObjectNav goal index (0..5) of a target category."""
    try:
        return TARGET_CATEGORIES.index(name)
    except ValueError:
        raise ValueError(
            f"{name!r} is not a target category; targets: {', '.join(TARGET_CATEGORIES)}"
        ) from None
