"""Export and import of episode sets in Habitat's ObjectNav-v1 dataset format.

Habitat-lab's ``ObjectNavDatasetV1`` reads a split file ``<root>/<split>/<split>.json.gz``
and, when that file's ``episodes`` list is empty, one content file per scene,
``<root>/<split>/content/<scene>.json.gz``. Each content file holds the scene's
``goals_by_category`` (keyed ``"<basename of scene_id>_<category>"``), its episodes and
the two category maps. :func:`export_habitat` writes that layout from an
:class:`~objnav_env.scene.dataset.episodes.EpisodeSet`; :func:`import_habitat` reads it back
(or a single split file with its episodes inline) into one.

Frames and units:

* Ours: world frame, z up, metres; the floor is z = 0; a yaw θ is radians
  counter-clockwise from +x, the robot heading being (cos θ, sin θ, 0).
* Habitat: y up, metres; an unrotated agent looks along -z. A point (x, y, z) of ours
  is (x, z, -y) in Habitat. Agent positions (episode starts, view points) are on the
  floor, Habitat y = 0 -- not at our camera height of 0.88 m
  (:class:`objnav_env.sim.camera.CameraConfig` ``mount_height``).
* Rotations are unit quaternions stored ``[x, y, z, w]`` (Habitat's
  ``quaternion_to_list``). Our yaw θ is the rotation by φ = θ - π/2 about Habitat's +y:
  ``[0, sin(φ/2), 0, cos(φ/2)]``. It turns the agent's forward (0, 0, -1) into
  (-sin φ, 0, -cos φ) = (cos θ, 0, -sin θ), which is our heading (cos θ, sin θ, 0)
  in Habitat's frame.

Scene assets: :func:`export_habitat` also writes each apartment as a scene dataset in the
layout of habitat-sim's HM3D (:func:`export_scene_assets`), under ``<out>/scene_datasets``
(Habitat's ``dataset.scenes_dir``)::

    scene_datasets/objnav_env/objnav_env.scene_dataset_config.json
    scene_datasets/objnav_env/<split>/<scene>/<scene>.glb              render mesh
    scene_datasets/objnav_env/<split>/<scene>/<scene>.semantic.glb     instance-coloured mesh
    scene_datasets/objnav_env/<split>/<scene>/<scene>.semantic.txt     instance → category
    scene_datasets/objnav_env/<split>/<scene>/<scene>.stage_config.json

and an episode's ``scene_id`` is ``objnav_env/<split>/<scene>/<scene>.glb``, relative to that
folder. The meshes are in Habitat's frame (y up, metres; a vertex (x, y, z) of ours is
(x, z, -y)), so episode positions and goals sit where the meshes put them. Each object
instance is one node (and mesh) named ``<category>_<semantic id>`` whose glTF ``extras``
hold ``category``, ``category_index`` (into :data:`~objnav_env.core.categories.CATEGORIES`),
``instance_id`` (ours; 0 for walls and floors), ``semantic_id`` and ``region``. An object's
semantic id is its instance id, so a goal's ``object_id`` names its semantic object; the
floors and the walls of a scene are one semantic object each, numbered after the largest
instance id. ``<scene>.semantic.txt`` is HM3D's descriptor: a header line
``HM3D Semantic Annotations``, then ``<semantic id>,<RRGGBB>,"<category>",<region>`` per
object (region: the object's room index, -1 for none), the colour being that object's
vertex colour in ``<scene>.semantic.glb``. Surfaces carry their base colour as vertex
colours; procedural textures are not exported. The layout follows HM3D's files; it is not
checked against habitat-sim here.

What is and is not comparable: episode ids, targets, start poses, goal instances, their
view points and the geodesic and Euclidean distances carry over. Fields we do not compute
are written as Habitat's "unknown":
``radius``, ``object_name_id``, ``room_id``, ``room_name``, ``start_room`` and
``shortest_paths`` are null, and every view point's ``iou`` is 1.0
(:data:`VIEW_POINT_IOU`; our view points are positions the goal is visible from within
the success distance, without a measured IoU). A view point's rotation faces the goal's
centre. ``info.closest_goal_object_id`` is the goal with the view point nearest to the
start in straight-line distance (our episodes store no per-goal geodesic distance).

Episode ids: habitat-lab renumbers episodes ``"0"``, ``"1"``, ... within each content file
when it loads a dataset, so a dataset it writes back (``ObjectNavDatasetV1.to_json``) has ids
that are unique only within a scene. :func:`import_habitat` accepts that: ids must be
unique within a scene, and if any id occurs in more than one scene every episode's id
becomes ``<scene>:<id>`` (:data:`SCENE_ID_SEPARATOR`); ids unique over the whole dataset are
kept as they are.

Run ``python -m objnav_env.pipelines.habitat --help`` for the command line.
"""

from __future__ import annotations

import gzip
import json
import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any

import numpy as np
import trimesh

from objnav_env.core.categories import CATEGORIES, TARGET_CATEGORIES
from objnav_env.scene.dataset.episodes import Episode, EpisodeSet, Goal
from objnav_env.scene.dataset.library import split_dir
from objnav_env.scene.io import validate as V
from objnav_env.scene.io.scenes import decode_json, load_scene
from objnav_env.scene.meshes import Part, scene_parts
from objnav_env.scene.spec import Scene, SceneError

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


# --------------------------------------------------------------------------- frames
def wrap_angle(angle: float) -> float:
    """The angle in radians wrapped to [-π, π)."""
    return (float(angle) + math.pi) % (2.0 * math.pi) - math.pi


def to_habitat_position(x: float, y: float, z: float = 0.0) -> list[float]:
    """A point of ours (x, y, z up; metres) as Habitat ``[x, y up, z]`` (metres), rounded.

    With the default z = 0 this is an agent position on the floor.
    """
    return [_number(x, POSITION_DIGITS), _number(z, POSITION_DIGITS), _number(-y, POSITION_DIGITS)]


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
        _number(math.sin(half), ROTATION_DIGITS),
        0.0,
        _number(math.cos(half), ROTATION_DIGITS),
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
    name = _basename(scene_id)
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


# --------------------------------------------------------------------------- export
def export_habitat(
    episodes: EpisodeSet,
    out: str | Path,
    *,
    dataset_dir: str | Path | None = None,
    scenes_dir: str | Path | None = None,
    meshes: bool = True,
) -> list[Path]:
    """Write an episode set as a Habitat ObjectNav-v1 dataset, with its scenes as meshes.

    Writes ``<out>/<split>/<split>.json.gz`` (no episodes inline, the category maps) and
    ``<out>/<split>/content/<scene>.json.gz`` for every scene with goals; with ``meshes``,
    also each of those scenes' assets (:func:`export_scene_assets`) under ``scenes_dir`` and
    the scene dataset config (see the module docstring for the layout). Episode files are
    gzip-compressed compact JSON with a zero timestamp, and the same input gives
    byte-identical files throughout. Existing files of the same names are replaced, and other
    ``*.json.gz`` files in ``content/`` are removed (Habitat would read them as episodes of
    this split). Every scene is loaded (and checked) before anything is written.

    Args:
        episodes: the episodes and goals (positions in our world frame, metres).
        out: dataset root folder.
        dataset_dir: the dataset folder whose ``<split>/<scene>.json`` scene files are
            exported (default: ``$OBJNAV_SCENES`` or the shipped ``scenes/``, as
            :func:`~objnav_env.scene.dataset.library.load_split`).
        scenes_dir: the scenes folder ``scene_id`` is relative to (Habitat's
            ``dataset.scenes_dir``); default ``<out>/scene_datasets``.
        meshes: write the scene assets; False writes only the episode files (whose
            ``scene_id`` still names where the meshes would be).

    Returns:
        The written paths: the split file first, then the content files by scene name;
        with ``meshes`` then each scene's assets (by scene name; per scene the render mesh,
        semantic mesh, semantic descriptor and stage config) and last the scene dataset
        config.

    Raises:
        ValueError: an episode's scene or target has no goals in ``episodes.goals``, or a
            goal's instance id is no object of its scene.
        SceneError: a scene file is missing or invalid.
    """
    split = episodes.split
    folder = Path(out) / split
    by_scene: dict[str, list[Episode]] = {}
    for episode in episodes.episodes:
        if not episodes.goals.get(episode.scene, {}).get(episode.target):
            raise ValueError(
                f"episode {episode.episode_id!r}: scene {episode.scene!r} has no {episode.target} goals"
            )
        by_scene.setdefault(episode.scene, []).append(episode)
    scenes = _load_scenes(episodes, dataset_dir) if meshes else {}
    (folder / CONTENT_DIR).mkdir(parents=True, exist_ok=True)
    maps = category_maps()
    split_path = folder / f"{split}{HABITAT_SUFFIX}"
    _write_gzip_json(split_path, {"episodes": [], **maps})
    written = [split_path]
    for scene in sorted(episodes.goals):
        scene_id = habitat_scene_id(split, scene)
        key = _basename(scene_id)
        goals = {
            f"{key}_{category}": [
                _goal_to_habitat(goal) for goal in episodes.goals[scene][category]
            ]
            for category in TARGET_CATEGORIES
            if category in episodes.goals[scene]
        }
        document = {
            "goals_by_category": goals,
            "episodes": [
                _episode_to_habitat(e, scene_id, episodes.goals[scene][e.target])
                for e in by_scene.get(scene, [])
            ],
            **maps,
        }
        path = folder / CONTENT_DIR / f"{scene}{HABITAT_SUFFIX}"
        _write_gzip_json(path, document)
        written.append(path)
    for stale in (folder / CONTENT_DIR).glob(f"*{HABITAT_SUFFIX}"):
        if stale not in written:
            stale.unlink()
    if meshes:
        root = Path(scenes_dir) if scenes_dir is not None else Path(out) / SCENES_DIR
        for name, scene in scenes.items():
            target = root / Path(habitat_scene_id(split, name)).parent
            written.extend(export_scene_assets(scene, target, name))
        written.append(write_scene_dataset_config(root / SCENE_ID_PREFIX))
    return written


def _load_scenes(episodes: EpisodeSet, dataset_dir: str | Path | None) -> dict[str, Scene]:
    """The scenes with goals, by name, each checked to hold its goals' instances."""
    root = Path(dataset_dir) if dataset_dir is not None else None
    scenes = {}
    for name in sorted(episodes.goals):
        scene = load_scene(split_dir(episodes.split, root) / f"{name}.json")
        ids = {obj.instance_id for obj in scene.objects}
        for category, goals in episodes.goals[name].items():
            missing = sorted(g.instance_id for g in goals if g.instance_id not in ids)
            if missing:
                raise ValueError(
                    f"scene {name!r} has no object(s) {missing} of its {category} goals"
                )
        scenes[name] = scene
    return scenes


def _goal_to_habitat(goal: Goal) -> dict[str, Any]:
    gx, gy, _ = goal.position
    return {
        "position": to_habitat_position(*goal.position),
        "radius": None,
        "object_id": goal.instance_id,
        "object_name": f"{goal.category}_{goal.instance_id}",
        "object_name_id": None,
        "object_category": goal.category,
        "room_id": None,
        "room_name": None,
        "view_points": [
            {
                "agent_state": {
                    "position": to_habitat_position(vx, vy),
                    "rotation": yaw_to_quaternion(math.atan2(gy - vy, gx - vx)),
                },
                "iou": VIEW_POINT_IOU,
            }
            for vx, vy in goal.view_points
        ],
    }


def _closest_goal(episode: Episode, goals: tuple[Goal, ...]) -> int:
    """Instance id of the goal whose nearest view point is nearest to the start (straight line)."""
    sx, sy = episode.start_position

    def distance(goal: Goal) -> float:
        return min((math.hypot(vx - sx, vy - sy) for vx, vy in goal.view_points), default=math.inf)

    return min(goals, key=distance).instance_id


def _episode_to_habitat(episode: Episode, scene_id: str, goals: tuple[Goal, ...]) -> dict[str, Any]:
    return {
        "episode_id": episode.episode_id,
        "scene_id": scene_id,
        "start_position": to_habitat_position(*episode.start_position),
        "start_rotation": yaw_to_quaternion(episode.start_yaw),
        "info": {
            "geodesic_distance": _number(episode.geodesic_distance, POSITION_DIGITS),
            "euclidean_distance": _number(episode.euclidean_distance, POSITION_DIGITS),
            "closest_goal_object_id": _closest_goal(episode, goals),
        },
        "goals": [],
        "start_room": None,
        "shortest_paths": None,
        "object_category": episode.target,
    }


def _write_gzip_json(path: Path, document: dict[str, Any]) -> None:
    text = json.dumps(document, separators=(",", ":"), allow_nan=False)
    path.write_bytes(gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0))


def _number(value: float, digits: int) -> float:
    return round(float(value), digits) + 0.0  # + 0.0 turns -0.0 into 0.0


def _basename(scene_id: str) -> str:
    return PurePosixPath(PureWindowsPath(scene_id).as_posix()).name


# --------------------------------------------------------------------------- scene assets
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


# --------------------------------------------------------------------------- import
def import_habitat(path: str | Path, split: str | None = None) -> EpisodeSet:
    """Read a Habitat ObjectNav-v1 dataset into an episode set.

    Reads the split file; if its ``episodes`` list is empty, reads every
    ``content/*.json.gz`` next to it (in name order), as Habitat does. Files may be
    gzip-compressed or plain JSON. Positions are converted to our frame (metres); the
    height of agent positions (Habitat y, the floor) is dropped, as our floor is z = 0.
    Yaws (radians in [-π, π)) come from the start rotations; an episode's goal ids are
    all goals of its category in its scene; an integer ``episode_id`` becomes a string.
    Episode ids need only be unique within a scene (habitat-lab renumbers them per scene):
    if one occurs in more than one scene, every id becomes ``<scene>:<id>``, else the ids
    are kept.
    View point rotations, ``iou`` and other fields we do not model are not kept (a view
    point's rotation need only be 4 finite numbers).

    Args:
        path: the split file, e.g. ``.../val/val.json.gz``.
        split: split name of the result (default: the file name without ``.json.gz``).

    Returns:
        The episodes in file order and the goals by scene name (scene_id basename
        without extensions, see :func:`scene_name`) and category.

    Raises:
        SceneError: naming the file and the field (e.g. ``episodes[3].start_rotation``)
            of the first problem: a missing key, a wrong type, a non-finite number, an
            unknown category, an episode whose category has no goals in its scene, a
            rotation that is not a unit yaw-only quaternion, an episode id repeated within
            a scene, or no episodes at all.
    """
    path = Path(path)
    document = _read_document(path)
    name = split if split is not None else _split_name(path)
    try:
        if not name.strip() or "/" in name or "\\" in name:
            raise V.FieldError(
                f"split name {name!r} must be non-empty and hold no path separator", V.ROOT
            )
        inline = _check_top_level(document, V.ROOT)
    except V.FieldError as error:
        raise SceneError(error.message, path=path, field=error.field) from None
    if inline:
        sources = [(path, document)]
    else:
        files = sorted((path.parent / CONTENT_DIR).glob(f"*{HABITAT_SUFFIX}"))
        if not files:
            raise SceneError(
                f"the split file lists no episodes and there is no {CONTENT_DIR}/*{HABITAT_SUFFIX} next to it",
                path=path,
                field="episodes",
            )
        sources = [(file, _read_document(file)) for file in files]
    state = _ImportState()
    for source, data in sources:
        try:
            state.add(data)
        except V.FieldError as error:
            raise SceneError(error.message, path=source, field=error.field) from None
    if not state.episodes:
        raise SceneError("the dataset holds no episodes", path=path, field="episodes")
    return EpisodeSet(name, state.goals, _unique_ids(state.episodes, path))


def _unique_ids(episodes: list[Episode], path: Path) -> tuple[Episode, ...]:
    """The episodes, their ids made ``<scene>:<id>`` if any id occurs in two scenes."""
    scenes_of: dict[str, set[str]] = {}
    for episode in episodes:
        scenes_of.setdefault(episode.episode_id, set()).add(episode.scene)
    if all(len(scenes) == 1 for scenes in scenes_of.values()):
        return tuple(episodes)
    renamed = tuple(
        replace(e, episode_id=f"{e.scene}{SCENE_ID_SEPARATOR}{e.episode_id}") for e in episodes
    )
    seen: set[str] = set()
    for index, episode in enumerate(renamed):
        if episode.episode_id in seen:  # only if scene names or ids hold the separator
            raise SceneError(
                "episode ids clash across scenes and the scene-qualified id "
                f"{episode.episode_id!r} is not unique either",
                path=path,
                field=V.join(V.join("episodes", index), "episode_id"),
            )
        seen.add(episode.episode_id)
    return renamed


class _ImportState:
    """Goals and episodes gathered over the files of one dataset."""

    def __init__(self) -> None:
        self.by_key: dict[str, tuple[str, tuple[Goal, ...]]] = {}  # goals key -> (category, goals)
        self.goals: dict[str, dict[str, tuple[Goal, ...]]] = {}  # scene -> category -> goals
        self.basenames: dict[str, str] = {}  # scene name -> scene_id basename
        self.episodes: list[Episode] = []
        self.ids: set[tuple[str, str]] = set()  # (scene, episode id): unique within a scene

    def add(self, document: Any) -> None:
        has_episodes = _check_top_level(document, V.ROOT)
        if "goals_by_category" in document:
            self._add_goals(document["goals_by_category"], "goals_by_category")
        elif has_episodes:
            raise V.FieldError("missing required field 'goals_by_category'", "goals_by_category")
        for index, value in enumerate(document["episodes"]):
            self._add_episode(value, V.join("episodes", index))

    def _add_goals(self, value: Any, where: str) -> None:
        V.json_object(value, where)
        for key, entries in value.items():
            at = V.join(where, key)
            category = next((c for c in TARGET_CATEGORIES if key.endswith(f"_{c}")), None)
            if category is None or len(key) <= len(category) + 1:
                raise V.FieldError(
                    f"expected a key '<scene basename>_<category>' with a target category "
                    f"({', '.join(TARGET_CATEGORIES)}), got {key!r}",
                    at,
                )
            if key in self.by_key:
                raise V.FieldError("these goals appear in more than one file of the dataset", at)
            basename = key[: -len(category) - 1]
            scene = scene_name(basename)
            if self.basenames.setdefault(scene, basename) != basename:
                raise V.FieldError(
                    f"scene basenames {self.basenames[scene]!r} and {basename!r} both give scene name {scene!r}",
                    at,
                )
            goals = _parse_goals(entries, at, category)
            known = {g.instance_id for gs in self.goals.get(scene, {}).values() for g in gs}
            for index, goal in enumerate(goals):
                if goal.instance_id in known:
                    raise V.FieldError(
                        f"object_id {goal.instance_id} appears more than once in scene {scene!r}",
                        V.join(V.join(at, index), "object_id"),
                    )
                known.add(goal.instance_id)
            self.by_key[key] = (category, goals)
            self.goals.setdefault(scene, {})[category] = goals

    def _add_episode(self, value: Any, where: str) -> None:
        V.json_object(value, where)
        raw_id = _member(value, "episode_id", where)
        if isinstance(raw_id, int) and not isinstance(raw_id, bool):
            episode_id = str(raw_id)
        else:
            episode_id = V.string()(raw_id, V.join(where, "episode_id"))
        scene_id = V.string()(_member(value, "scene_id", where), V.join(where, "scene_id"))
        if (scene_name(scene_id), episode_id) in self.ids:
            raise V.FieldError(
                f"duplicate episode id {episode_id!r} in scene {scene_name(scene_id)!r}",
                V.join(where, "episode_id"),
            )
        hx, _, hz = _VECTOR3(
            _member(value, "start_position", where), V.join(where, "start_position")
        )
        yaw = _yaw(_member(value, "start_rotation", where), V.join(where, "start_rotation"))
        at_info = V.join(where, "info")
        info = V.json_object(_member(value, "info", where), at_info)
        geodesic = _DISTANCE(
            _member(info, "geodesic_distance", at_info), V.join(at_info, "geodesic_distance")
        )
        euclidean = _DISTANCE(
            _member(info, "euclidean_distance", at_info), V.join(at_info, "euclidean_distance")
        )
        at_category = V.join(where, "object_category")
        category = _TARGET(_member(value, "object_category", where), at_category)
        key = f"{_basename(scene_id)}_{category}"
        if key not in self.by_key:
            raise V.FieldError(
                f"no {category} goals for scene_id {scene_id!r}: goals_by_category has no key {key!r}",
                at_category,
            )
        goals = self.by_key[key][1]
        if "closest_goal_object_id" in info and info["closest_goal_object_id"] is not None:
            at_closest = V.join(at_info, "closest_goal_object_id")
            closest = V.integer()(info["closest_goal_object_id"], at_closest)
            if closest not in {g.instance_id for g in goals}:
                raise V.FieldError(
                    f"object {closest} is not one of the episode's {category} goals", at_closest
                )
        self.ids.add((scene_name(scene_id), episode_id))
        self.episodes.append(
            Episode(
                episode_id=episode_id,
                scene=scene_name(scene_id),
                start_position=(hx + 0.0, -hz + 0.0),
                start_yaw=yaw,
                target=category,
                goal_ids=tuple(g.instance_id for g in goals),
                geodesic_distance=geodesic,
                euclidean_distance=euclidean,
            )
        )


_VECTOR3 = V.vector(3, V.number(), "numbers [x, y, z]")
_QUATERNION = V.vector(4, V.number(), "numbers [x, y, z, w]")
_DISTANCE = V.number(low=0.0)
_TARGET = V.choice(TARGET_CATEGORIES, "target category")
_CATEGORY_MAP = V.mapping(V.string(), V.integer())


def _yaw(value: Any, where: str) -> float:
    try:
        return quaternion_to_yaw(_QUATERNION(value, where))
    except ValueError as error:
        raise V.FieldError(str(error), where) from None


def _nonempty_array(value: Any, where: str, items: str, when_empty: str) -> None:
    if not isinstance(value, list):
        raise V.FieldError(f"expected an array of {items}, got {V.describe(value)}", where)
    if not value:
        raise V.FieldError(when_empty, where)


def _parse_goals(entries: Any, where: str, category: str) -> tuple[Goal, ...]:
    _nonempty_array(entries, where, "goals", "a key of goals_by_category needs at least one goal")
    goals = []
    for index, entry in enumerate(entries):
        at = V.join(where, index)
        V.json_object(entry, at)
        position = from_habitat_position(
            _VECTOR3(_member(entry, "position", at), V.join(at, "position"))
        )
        object_id = V.integer(low=1)(_member(entry, "object_id", at), V.join(at, "object_id"))
        at_category = V.join(at, "object_category")
        found = _TARGET(_member(entry, "object_category", at), at_category)
        if found != category:
            raise V.FieldError(f"expected {category!r} as in the key, got {found!r}", at_category)
        at_views = V.join(at, "view_points")
        views = _member(entry, "view_points", at)
        _nonempty_array(views, at_views, "view points", "a goal needs at least one view point")
        points = []
        for number, view in enumerate(views):
            at_view = V.join(at_views, number)
            V.json_object(view, at_view)
            at_state = V.join(at_view, "agent_state")
            state = V.json_object(_member(view, "agent_state", at_view), at_state)
            vx, vy, _ = from_habitat_position(
                _VECTOR3(_member(state, "position", at_state), V.join(at_state, "position"))
            )
            if "rotation" in state:
                _QUATERNION(state["rotation"], V.join(at_state, "rotation"))
            if "iou" in view and view["iou"] is not None:
                V.number()(view["iou"], V.join(at_view, "iou"))
            points.append((vx, vy))
        goals.append(Goal(object_id, category, position, tuple(points)))
    return tuple(goals)


def _check_top_level(document: Any, where: str) -> bool:
    """Check the shape every split and content file shares; True if it lists episodes."""
    if not isinstance(document, dict):
        raise V.FieldError(
            f"expected a JSON object at the top level, got {V.describe(document)}", where
        )
    V.json_object(document, where)
    episodes = _member(document, "episodes", where)
    if not isinstance(episodes, list):
        raise V.FieldError(
            f"expected an array, got {V.describe(episodes)}", V.join(where, "episodes")
        )
    for name in ("category_to_task_category_id", "category_to_scene_annotation_category_id"):
        if name in document:
            _CATEGORY_MAP(document[name], V.join(where, name))
    return bool(episodes)


def _member(value: dict[str, Any], key: str, where: str) -> Any:
    if key not in value:
        raise V.FieldError(f"missing required field {key!r}", V.join(where, key))
    return value[key]


def _read_document(path: Path) -> Any:
    """Decode a (gzip-compressed or plain) JSON file strictly; errors name the file."""
    if not path.is_file():
        raise SceneError(
            "file not found" if not path.exists() else "not a file", path=path, field=V.ROOT
        )
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise SceneError(f"cannot read file: {error.strerror}", path=path, field=V.ROOT) from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as error:
            raise SceneError(f"not a valid gzip file ({error})", path=path, field=V.ROOT) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise SceneError(
            f"not UTF-8 JSON ({error.reason} at byte {error.start})", path=path, field=V.ROOT
        ) from None
    return decode_json(text, path)


def _split_name(path: Path) -> str:
    name = path.name
    for suffix in (HABITAT_SUFFIX, ".json"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return path.stem
