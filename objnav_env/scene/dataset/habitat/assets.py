"""Each apartment as a scene dataset in the layout of habitat-sim's HM3D (render mesh, semantic
mesh, semantic descriptor, stage config)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from objnav_env.core.categories import CATEGORIES

#: First component of the ``scene_id`` of exported episodes.
from objnav_env.scene.dataset.habitat.frames import (
    HABITAT_FRONT,
    HABITAT_UP,
    MESH_SUFFIX,
    SCENE_DATASET_CONFIG,
    SEMANTIC_HEADER,
    SEMANTIC_MESH_SUFFIX,
    SEMANTIC_TEXT_SUFFIX,
    STAGE_CONFIG_SUFFIX,
    TO_HABITAT,
)
from objnav_env.scene.meshes import Part, scene_parts
from objnav_env.scene.spec import Scene


@dataclass(frozen=True)
class SemanticObject:
    """One semantic object of an exported scene (a node of its meshes, a descriptor line).

    Attributes:
        semantic_id: its id in the semantic descriptor and mesh (>= 1).
        category: its category name (:data:`~objnav_env.core.categories.CATEGORIES`).
        instance_id: our instance id (equal to ``semantic_id``); 0 for the floors and walls
            a scene describes as rooms and wall segments.
        region: its room index, -1 for none.
        color: its colour in the semantic mesh, RGB 0-255.
    """

    semantic_id: int
    category: str
    instance_id: int
    region: int
    color: tuple[int, int, int]

    @property
    def node(self) -> str:
        """Its node and mesh name: ``<category>_<semantic id>``."""
        return f"{self.category}_{self.semantic_id}"

    @property
    def hex_color(self) -> str:
        """Its colour as HM3D writes it, ``RRGGBB`` (upper-case hex)."""
        return "".join(f"{channel:02X}" for channel in self.color)


def semantic_color(semantic_id: int) -> tuple[int, int, int]:
    """A distinct, non-black RGB (0-255) for a semantic id in [1, 2**24).

    Multiplying by an odd constant modulo 2**24 is a bijection, so different ids get
    different colours, and only id 0 (unannotated) would be black.
    """
    code = (int(semantic_id) * 0x9E3779) & 0xFFFFFF
    return ((code >> 16) & 0xFF, (code >> 8) & 0xFF, code & 0xFF)


def scene_semantic_groups(scene: Scene) -> list[tuple[SemanticObject, list[Part]]]:
    """The scene's parts grouped into semantic objects, by semantic id.

    Objects keep their instance id; the structure (instance 0: floors, walls) becomes one
    object per category, numbered after the largest instance id in order of appearance.
    """
    parts = scene_parts(scene)
    rooms = {obj.instance_id: obj.room for obj in scene.objects}
    next_id = max(rooms, default=0) + 1
    groups: dict[tuple[str, int], tuple[SemanticObject, list[Part]]] = {}
    for part in parts:
        key = (part.category, part.instance_id)
        if key not in groups:
            if part.instance_id:
                semantic_id, room = part.instance_id, rooms.get(part.instance_id)
            else:
                semantic_id, room, next_id = next_id, None, next_id + 1
            region = -1 if room is None else int(room)
            found = SemanticObject(
                semantic_id, part.category, part.instance_id, region, semantic_color(semantic_id)
            )
            groups[key] = (found, [])
        groups[key][1].append(part)
    return sorted(groups.values(), key=lambda group: group[0].semantic_id)


def _habitat_mesh(
    parts: list[Part], color: tuple[int, int, int] | None, info: SemanticObject
) -> trimesh.Trimesh:
    """The parts as one mesh in Habitat's frame with vertex colours: each part's base colour,
    or ``color`` for all (the semantic mesh). ``metadata`` becomes the glTF ``extras``."""
    vertices, faces, colors, offset = [], [], [], 0
    for part in parts:
        vertices.append(np.asarray(part.mesh.vertices, dtype=np.float64) @ TO_HABITAT.T)
        faces.append(np.asarray(part.mesh.faces, dtype=np.int64) + offset)
        rgb = color if color is not None else [int(round(255 * c)) for c in part.appearance.color]
        colors.append(np.tile([*rgb, 255], (len(part.mesh.vertices), 1)))
        offset += len(part.mesh.vertices)
    mesh = trimesh.Trimesh(
        np.concatenate(vertices),
        np.concatenate(faces),
        vertex_colors=np.concatenate(colors).astype(np.uint8),
        process=False,  # keep every vertex and face as built (no merging): deterministic output
    )
    mesh.metadata = {
        "category": info.category,
        "category_index": CATEGORIES.index(info.category),
        "instance_id": info.instance_id,
        "semantic_id": info.semantic_id,
        "region": info.region,
    }
    return mesh


def export_scene_assets(scene: Scene, folder: str | Path, name: str | None = None) -> list[Path]:
    """Write one scene's Habitat assets (HM3D layout) into ``folder``.

    Writes ``<name>.glb`` (render mesh), ``<name>.semantic.glb`` (each object in its
    :func:`semantic_color`), ``<name>.semantic.txt`` (HM3D descriptor) and
    ``<name>.stage_config.json`` (habitat-sim stage: those three files, y up, front -z).
    Meshes are in Habitat's frame (y up, metres), one node per :class:`SemanticObject`;
    see the module docstring.

    Args:
        scene: the scene (our world frame, z up, metres).
        folder: the output folder, created if missing.
        name: file name stem (default: ``scene.name``).

    Returns:
        The four paths, in the order above.
    """
    name = name or scene.name
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    groups = scene_semantic_groups(scene)
    paths = []
    for suffix, semantic in ((MESH_SUFFIX, False), (SEMANTIC_MESH_SUFFIX, True)):
        bundle = trimesh.Scene()
        for info, parts in groups:
            mesh = _habitat_mesh(parts, info.color if semantic else None, info)
            bundle.add_geometry(mesh, node_name=info.node, geom_name=info.node)
        path = folder / f"{name}{suffix}"
        path.write_bytes(bundle.export(file_type="glb"))
        paths.append(path)
    lines = [SEMANTIC_HEADER] + [
        f'{info.semantic_id},{info.hex_color},"{info.category}",{info.region}' for info, _ in groups
    ]
    text_path = folder / f"{name}{SEMANTIC_TEXT_SUFFIX}"
    text_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    stage = {
        "render_asset": f"{name}{MESH_SUFFIX}",
        "semantic_asset": f"{name}{SEMANTIC_MESH_SUFFIX}",
        "semantic_descriptor_filename": f"{name}{SEMANTIC_TEXT_SUFFIX}",
        "up": list(HABITAT_UP),
        "front": list(HABITAT_FRONT),
        "semantic_up": list(HABITAT_UP),
        "semantic_front": list(HABITAT_FRONT),
        "origin": [0.0, 0.0, 0.0],
        "units_to_meters": 1.0,
    }
    stage_path = folder / f"{name}{STAGE_CONFIG_SUFFIX}"
    stage_path.write_text(json.dumps(stage, indent=2) + "\n", encoding="utf-8")
    return [*paths, text_path, stage_path]


def write_scene_dataset_config(folder: str | Path) -> Path:
    """Write ``objnav_env.scene_dataset_config.json`` into ``folder`` (the scene dataset root).

    It points habitat-sim at every ``<split>/<scene>/<scene>.stage_config.json`` below it
    and sets the stages' frame (y up, front -z). Pass it as Habitat's
    ``simulator.scene_dataset`` to get the semantic meshes and descriptors.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    config = {
        "stages": {
            "default_attributes": {
                "up": list(HABITAT_UP),
                "front": list(HABITAT_FRONT),
                "origin": [0.0, 0.0, 0.0],
            },
            "paths": {".json": [f"*/*/*{STAGE_CONFIG_SUFFIX}"]},
        },
    }
    path = folder / SCENE_DATASET_CONFIG
    path.write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return path
