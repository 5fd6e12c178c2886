"""Frames, units and ids shared by the Habitat export and import (see the package docstring)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import PurePosixPath, PureWindowsPath

import numpy as np

from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES

#: First component of the ``scene_id`` of exported episodes.

SCENE_ID_PREFIX = "objnav_env"
#: Suffix of the split file and of content files.
HABITAT_SUFFIX = ".json.gz"
#: Folder of per-scene content files, next to the split file.
CONTENT_DIR = "content"
#: ``iou`` written for every view point (not measured; see the module docstring).
VIEW_POINT_IOU = 1.0
#: Allowed deviation of a rotation from a unit, yaw-only quaternion (per component / norm).
QUATERNION_TOLERANCE = 1e-3
#: Decimals of exported positions and distances (metres) and quaternion components.
POSITION_DIGITS = 4
ROTATION_DIGITS = 6
#: Extensions stripped from a scene_id's basename to get our scene name (repeatedly).
SCENE_EXTENSIONS = (".json", ".glb", ".gltf", ".basis", ".ply", ".obj", ".navmesh", ".gz")
#: Folder of the scene datasets next to the episode splits (Habitat's ``dataset.scenes_dir``).
SCENES_DIR = "scene_datasets"
#: File names of one scene's assets, after the scene name.
MESH_SUFFIX = ".glb"
SEMANTIC_MESH_SUFFIX = ".semantic.glb"
SEMANTIC_TEXT_SUFFIX = ".semantic.txt"
STAGE_CONFIG_SUFFIX = ".stage_config.json"
#: The scene dataset config, in ``<scenes dir>/objnav_env/``.
SCENE_DATASET_CONFIG = f"{SCENE_ID_PREFIX}.scene_dataset_config.json"
#: First line of an HM3D semantic descriptor (habitat-sim checks it).
SEMANTIC_HEADER = "HM3D Semantic Annotations"
#: Joins scene and episode id when ids clash across scenes (see :func:`import_habitat`).
SCENE_ID_SEPARATOR = ":"
#: Habitat's world axes: +y up, an unrotated agent (and a stage's front) faces -z.
HABITAT_UP = (0.0, 1.0, 0.0)
HABITAT_FRONT = (0.0, 0.0, -1.0)
#: Our world frame (z up) to Habitat's (y up): (x, y, z) -> (x, z, -y), a rotation.
TO_HABITAT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def wrap_angle(angle: float) -> float:
    """The angle in radians wrapped to [-π, π)."""
    return (float(angle) + math.pi) % (2.0 * math.pi) - math.pi


def to_habitat_position(x: float, y: float, z: float = 0.0) -> list[float]:
    """A point of ours (x, y, z up; metres) as Habitat ``[x, y up, z]`` (metres), rounded.

    With the default z = 0 this is an agent position on the floor.
    """
    return [rounded(x, POSITION_DIGITS), rounded(z, POSITION_DIGITS), rounded(-y, POSITION_DIGITS)]


def from_habitat_position(position: Sequence[float]) -> tuple[float, float, float]:
    """A Habitat point ``[x, y up, z]`` (metres) as ours (x, y, z up; metres)."""
    hx, hy, hz = (float(value) for value in position)
    return (hx + 0.0, -hz + 0.0, hy + 0.0)


def yaw_to_quaternion(yaw: float) -> list[float]:
    """Our yaw (radians, counter-clockwise from +x about +z) as a Habitat rotation.

    Returns:
        ``[x, y, z, w]`` of the rotation by ``yaw - π/2`` about Habitat's +y (up) axis,
        components rounded to :data:`ROTATION_DIGITS` decimals.
    """
    half = (float(yaw) - math.pi / 2.0) / 2.0
    return [
        0.0,
        rounded(math.sin(half), ROTATION_DIGITS),
        0.0,
        rounded(math.cos(half), ROTATION_DIGITS),
    ]


def quaternion_to_yaw(rotation: Sequence[float], tolerance: float = QUATERNION_TOLERANCE) -> float:
    """Our yaw (radians in [-π, π), counter-clockwise from +x) of a Habitat rotation.

    Args:
        rotation: ``[x, y, z, w]``, a rotation about Habitat's +y axis only.
        tolerance: how far the norm may be from 1, and the x and z components (of the
            normalised quaternion) from 0.

    Raises:
        ValueError: the quaternion is not of unit length, or it tilts (has a rotation
            about a horizontal axis).
    """
    x, y, z, w = (float(value) for value in rotation)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or abs(norm - 1.0) > tolerance:
        raise ValueError(f"expected a unit quaternion [x, y, z, w], got one of norm {norm:.6g}")
    if max(abs(x), abs(z)) / norm > tolerance:
        raise ValueError(
            "expected a rotation about the up axis only, [0, sin(a/2), 0, cos(a/2)]; "
            f"x = {x:.6g} and z = {z:.6g} tilt the agent"
        )
    return wrap_angle(2.0 * math.atan2(y, w) + math.pi / 2.0)


def habitat_scene_id(split: str, scene: str) -> str:
    """The ``scene_id`` written for one of our scenes: its render mesh relative to the scenes
    folder, ``objnav_env/<split>/<scene>/<scene>.glb``."""
    return f"{SCENE_ID_PREFIX}/{split}/{scene}/{scene}{MESH_SUFFIX}"


def scene_name(scene_id: str) -> str:
    """Our scene name of a Habitat ``scene_id``: its basename without :data:`SCENE_EXTENSIONS`.

    ``"objnav_env/val/val_003.json"`` → ``"val_003"``;
    ``"hm3d/val/00800-TEEsavR23oF/TEEsavR23oF.basis.glb"`` → ``"TEEsavR23oF"``.
    """
    name = scene_basename(scene_id)
    changed = True
    while changed:
        changed = False
        for extension in SCENE_EXTENSIONS:
            if name.lower().endswith(extension) and len(name) > len(extension):
                name = name[: -len(extension)]
                changed = True
    return name


def category_maps() -> dict[str, dict[str, int]]:
    """The two category maps of an exported dataset.

    ``category_to_task_category_id`` maps each target category to its ObjectNav goal
    index (position in :data:`~objnav_env.core.categories.TARGET_CATEGORIES`);
    ``category_to_scene_annotation_category_id`` to its semantic class index (position
    in :data:`~objnav_env.core.categories.CATEGORIES`).
    """
    return {
        "category_to_task_category_id": {
            name: index for index, name in enumerate(TARGET_CATEGORIES)
        },
        "category_to_scene_annotation_category_id": {
            name: CATEGORIES.index(name) for name in TARGET_CATEGORIES
        },
    }


def rounded(value: float, digits: int) -> float:
    """``value`` rounded to ``digits`` decimals, never ``-0.0`` (the files stay diff-stable)."""
    return round(float(value), digits) + 0.0  # + 0.0 turns -0.0 into 0.0


def scene_basename(scene_id: str) -> str:
    """The file name of a ``scene_id`` (POSIX or Windows separators)."""
    return PurePosixPath(PureWindowsPath(scene_id).as_posix()).name
