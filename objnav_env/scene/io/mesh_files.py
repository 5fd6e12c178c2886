"""External mesh scenes ("bring your own apartment") and file-backed object meshes.

Two routes turn mesh files into a :class:`~objnav_env.scene.spec.Scene`:

* a *mesh manifest* JSON (``"format": "objnav_env.mesh_scene"``) listing one
  mesh file per object with its category and pose, see :func:`scene_from_manifest`;
* a single ``.glb``/``.gltf`` file whose node names start with a category name
  (``chair_01``, ``floor``, ``wall.003``), or a single ``.obj``/``.ply``/``.stl``
  file whose file name does, see :func:`scene_from_mesh_file`.

Mesh files are read with trimesh in metres, z up unless told ``up="y"``. Every
object's local frame puts the origin at the centre of its bounding-box footprint
at its lowest point, like procedural objects, and ``ObjectSpec.size`` is the
extents of that local mesh (see :func:`load_object_mesh`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np
import trimesh

from objnav_env.core.limits import (
    MANIFEST_MESHES,
    MESH_MB,
    MESH_NODES,
    MESH_TRIANGLES,
    contained,
)
from objnav_env.scene.io import schema as S
from objnav_env.scene.io.checks import CheckContext, run_checks
from objnav_env.scene.spec import (
    Appearance,
    Lighting,
    MeshRef,
    ObjectSpec,
    Scene,
    SceneError,
)

MANIFEST_FORMAT = "objnav_env.mesh_scene"
MANIFEST_VERSIONS: tuple[int, ...] = (1,)
#: Files that are split into one object per node.
SPLIT_SUFFIXES: tuple[str, ...] = (".glb", ".gltf")
#: Files that make one object, named by the file stem.
SINGLE_SUFFIXES: tuple[str, ...] = (".obj", ".ply", ".stl")
DEFAULT_WALL_HEIGHT = 2.5
#: Colour of a mesh that carries none, RGB in [0, 1].
DEFAULT_COLOR = (0.7, 0.7, 0.7)
#: Rotations that take a file's up axis to +z (4×4 homogeneous).
UP_TRANSFORMS: dict[str, np.ndarray] = {
    "z": np.eye(4),
    "y": trimesh.transformations.rotation_matrix(
        np.pi / 2, (1.0, 0.0, 0.0)
    ),  # (x, y, z) -> (x, -z, y)
}


class MeshFileError(Exception):
    """A mesh file cannot be read or lacks what was asked of it."""

    #: The MeshRef / manifest field to blame.
    field = "path"


class MissingNodeError(MeshFileError):
    """A glb/gltf file has no node of the requested name."""

    field = "node"


@dataclass(frozen=True)
class LocalMesh:
    """A file mesh in its object's local frame.

    Attributes:
        mesh: triangles, metres, origin at the bottom centre of the footprint.
        offset: where that origin was in the (scaled, z-up) file frame, metres.
        color: RGB in [0, 1] taken from the file's material, or the default.
    """

    mesh: trimesh.Trimesh
    offset: tuple[float, float, float]
    color: tuple[float, float, float]


# --------------------------------------------------------------------------- file reading
@lru_cache(maxsize=8)
def _read_scene(path: str, stamp: tuple[int, int]) -> trimesh.Scene:
    """The file as a trimesh scene (cached per path and modification stamp), within the
    mesh caps (:func:`check_mesh_file` before reading, the triangle and node counts after)."""
    del stamp  # part of the cache key only
    check_mesh_file(Path(path))
    try:
        loaded = trimesh.load_scene(path)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise MeshFileError(f"cannot read mesh file {path}: {type(exc).__name__}: {exc}") from exc
    meshes = [g for g in loaded.geometry.values() if isinstance(g, trimesh.Trimesh)]
    MESH_NODES.check(path, len(loaded.graph.nodes_geometry), "its count of geometry nodes")
    MESH_TRIANGLES.check(path, sum(len(g.faces) for g in meshes), "its count of triangles")
    return loaded


def check_mesh_file(path: Path) -> None:
    """Refuse a mesh file over the caps before it is parsed.

    Checks the file's size against ``OBJNAV_MAX_MESH_MB``; for glTF, also that every buffer
    or image it names by ``uri`` is an embedded ``data:`` URI or a file inside the glTF's
    folder (symlinks resolved), that the file and those together are within the size cap,
    and that the node count and the triangles its accessors declare are within
    ``OBJNAV_MAX_MESH_NODES`` and ``OBJNAV_MAX_MESH_TRIANGLES``.

    Raises:
        UnsafeInputError: naming the file, the cap and its override.
    """
    size = path.stat().st_size
    MESH_MB.check(path, size, "the file")
    suffix = path.suffix.lower()
    if suffix not in SPLIT_SUFFIXES:
        return
    document = _gltf_json(path)
    if not isinstance(document, dict):
        return  # not glTF after all: trimesh names what is wrong
    total = size
    for kind in ("buffers", "images"):
        for item in _list(document.get(kind)):
            uri = item.get("uri") if isinstance(item, dict) else None
            if not isinstance(uri, str) or uri.startswith("data:"):
                continue
            target = contained(unquote(uri), path.parent, source=path)
            total += target.stat().st_size if target.is_file() else 0
    MESH_MB.check(path, total, "the file with the buffers and images it names")
    MESH_NODES.check(path, len(_list(document.get("nodes"))), "its count of nodes")
    MESH_TRIANGLES.check(path, _declared_triangles(document), "the triangles it declares")


def _list(value: Any) -> list:
    return value if isinstance(value, list) else []


def _gltf_json(path: Path) -> Any:
    """The JSON of a .gltf, or of a .glb's first chunk; None when it is not readable as such."""
    try:
        with path.open("rb") as stream:
            if path.suffix.lower() == ".glb":
                header = stream.read(20)
                if len(header) < 20 or header[:4] != b"glTF":
                    return None
                length = int.from_bytes(header[12:16], "little")
                text = stream.read(min(length, MESH_MB.bytes))
            else:
                text = stream.read(MESH_MB.bytes)
        return json.loads(text)
    except (OSError, ValueError, RecursionError):
        return None


def _declared_triangles(document: dict) -> int:
    """The triangles a glTF's mesh primitives declare (index count / 3, else vertex count / 3)."""
    accessors = _list(document.get("accessors"))

    def count(index: Any) -> int:
        if isinstance(index, int) and 0 <= index < len(accessors):
            value = accessors[index].get("count", 0) if isinstance(accessors[index], dict) else 0
            return value if isinstance(value, int) and value > 0 else 0
        return 0

    total = 0
    for mesh in _list(document.get("meshes")):
        for primitive in _list(mesh.get("primitives") if isinstance(mesh, dict) else None):
            if not isinstance(primitive, dict):
                continue
            attributes = primitive.get("attributes")
            positions = attributes.get("POSITION") if isinstance(attributes, dict) else None
            total += (
                count(primitive["indices"]) if "indices" in primitive else count(positions)
            ) // 3
    return total


def _scene_of(path: Path) -> trimesh.Scene:
    if not path.is_file():
        raise MeshFileError(f"mesh file {path} not found")
    info = path.stat()
    return _read_scene(str(path.resolve()), (info.st_mtime_ns, info.st_size))


def _color_of(geometry: trimesh.Trimesh) -> tuple[float, float, float]:
    try:
        visual = geometry.visual
        if visual.kind == "texture":
            rgba = visual.material.main_color
        elif visual.defined:
            rgba = visual.main_color
        else:
            return DEFAULT_COLOR
        return tuple(round(float(c) / 255.0, 4) for c in rgba[:3])  # type: ignore[return-value]
    except Exception:  # odd or missing materials: fall back to grey
        return DEFAULT_COLOR


def node_geometries(loaded: trimesh.Scene) -> list[tuple[str, str, trimesh.Trimesh]]:
    """``(node name, geometry name, mesh in the file frame)`` for each triangle node."""
    result = []
    for node in loaded.graph.nodes_geometry:
        transform, geometry_name = loaded.graph[node]
        geometry = loaded.geometry.get(geometry_name)
        if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
            result.append(
                (str(node), str(geometry_name), geometry.copy().apply_transform(transform))
            )
    return sorted(result, key=lambda item: item[0])


@lru_cache(maxsize=8)
def _pieces(path: str, stamp: tuple[int, int]) -> tuple[tuple[str, str, trimesh.Trimesh], ...]:
    """:func:`node_geometries` of a file, cached (treat the meshes as read-only)."""
    return tuple(node_geometries(_read_scene(path, stamp)))


@lru_cache(maxsize=512)
def _local_mesh(
    path: str, stamp: tuple[int, int], node: str | None, scale: float, up: str
) -> LocalMesh:
    everything = _pieces(path, stamp)
    if node is None:
        pieces = list(everything)
    else:  # a node name wins over a geometry name
        pieces = (
            [p for p in everything if p[0] == node] or [p for p in everything if p[1] == node]
        )[:1]
    if node is not None and not pieces:
        names = ", ".join(p[0] for p in everything) or "none"
        raise MissingNodeError(f"mesh file {path} has no node {node!r}; its nodes: {names}")
    if not pieces:
        raise MeshFileError(f"mesh file {path} contains no triangles")
    mesh = (
        trimesh.util.concatenate([p[2] for p in pieces]) if len(pieces) > 1 else pieces[0][2].copy()
    )
    mesh.apply_scale(scale)
    mesh.apply_transform(UP_TRANSFORMS[up])
    (xmin, ymin, zmin), (xmax, ymax, _) = mesh.bounds
    offset = ((xmin + xmax) / 2.0, (ymin + ymax) / 2.0, zmin)
    mesh.apply_translation([-c for c in offset])
    return LocalMesh(mesh, tuple(float(c) for c in offset), _color_of(pieces[0][2]))  # type: ignore[arg-type]


def read_local_mesh(
    path: Path, *, node: str | None = None, scale: float = 1.0, up: str = "z"
) -> LocalMesh:
    """Read a mesh file into its object's local frame.

    Args:
        path: the mesh file.
        node: one node (or geometry) of a glb/gltf scene, or None for the whole file.
        scale: uniform scale of the file coordinates.
        up: the file's up axis, a key of :data:`UP_TRANSFORMS`.

    Raises:
        MeshFileError: the file is missing, unreadable, empty or lacks ``node``.
    """
    _scene_of(path)  # existence check and error message
    info = path.stat()
    cached = _local_mesh(
        str(path.resolve()), (info.st_mtime_ns, info.st_size), node, float(scale), up
    )
    return LocalMesh(cached.mesh.copy(), cached.offset, cached.color)


def _base_dir(scene: Scene) -> Path:
    return Path(scene.source).parent if scene.source else Path.cwd()


def load_object_mesh(scene: Scene, obj: ObjectSpec) -> trimesh.Trimesh:
    """The mesh of a file-backed object in its local frame (metres, z up).

    The file (``obj.mesh.path``, relative to the folder of ``scene.source``, or to
    the working directory if the scene has no source) is scaled by
    ``obj.mesh.scale``, turned z-up and shifted so the origin is the bottom centre
    of its footprint; place it with the object's pose (yaw about +z, then
    ``position``). The result is a fresh copy the caller may modify.

    Raises:
        SceneError: the object is not file-backed, or its file is missing/corrupt.
    """
    index = next((i for i, o in enumerate(scene.objects) if o is obj), None)
    if index is None:
        index = next((i for i, o in enumerate(scene.objects) if o == obj), None)
    where = f"objects[{index}].mesh" if index is not None else f"object {obj.instance_id}.mesh"
    if obj.mesh.kind != "file" or obj.mesh.path is None:
        raise SceneError(
            f"mesh kind is {obj.mesh.kind!r}; only kind 'file' has a mesh file (procedural objects are built by "
            "objnav_env.scene.furniture.catalog.build_parts)",
            path=scene.source,
            field=where,
        )
    try:
        return read_local_mesh(
            _base_dir(scene) / obj.mesh.path,
            node=obj.mesh.node,
            scale=obj.mesh.scale,
            up=obj.mesh.up,
        ).mesh
    except MeshFileError as exc:
        raise SceneError(str(exc), path=scene.source, field=S.join(where, exc.field)) from None


# --------------------------------------------------------------------------- manifests
MANIFEST_ENTRY = S.record(
    (
        S.Field("file", S.string()),
        S.Field("category", S.choice(S.OBJECT_CATEGORIES, "category")),
        S.Field("position", S.XYZ, (0.0, 0.0, 0.0)),
        S.Field("yaw", S.number(), 0.0),
        S.Field("scale", S.number(positive=True), 1.0),
        S.Field("up", S.choice(S.UP_AXES, "up axis"), "z"),
        S.Field("node", S.nullable(S.string()), None),
        S.Field("appearance", S.nullable(S.APPEARANCE), None),
        S.Field("room", S.nullable(S.integer(low=0)), None),
    )
)

MANIFEST = S.record(
    (
        *S.header(MANIFEST_FORMAT, MANIFEST_VERSIONS),
        S.Field("name", S.string()),
        S.Field("wall_height", S.number(positive=True), DEFAULT_WALL_HEIGHT),
        S.Field("rooms", S.array(S.ROOM), ()),
        S.Field("meshes", S.array(MANIFEST_ENTRY)),
        S.Field("lighting", S.LIGHTING, Lighting()),
    )
)


def _require_floor(
    objects: list[ObjectSpec] | tuple[ObjectSpec, ...], where: str, how: str
) -> None:
    if not any(obj.category == "floor" for obj in objects):
        raise S.FieldError(
            f"no mesh has category 'floor'; the floor's footprint is the walkable area. {how}",
            where,
        )


def _placed_object(
    instance_id: int,
    category: str,
    ref: MeshRef,
    local: LocalMesh,
    position: tuple[float, float, float],
    yaw: float,
    appearance: Appearance | None,
    room: int | None,
) -> ObjectSpec:
    """An ObjectSpec whose pose puts the local mesh where the file frame put it."""
    c, s = np.cos(yaw), np.sin(yaw)
    ox, oy, oz = local.offset
    origin = (position[0] + c * ox - s * oy, position[1] + s * ox + c * oy, position[2] + oz)
    return ObjectSpec(
        instance_id=instance_id,
        category=category,
        position=tuple(round(float(v), 6) for v in origin),  # type: ignore[arg-type]
        yaw=float(yaw),
        size=tuple(round(float(v), 6) for v in local.mesh.extents),  # type: ignore[arg-type]
        mesh=ref,
        appearance=appearance or Appearance(color=local.color),
        room=room,
    )


def scene_from_manifest(data: Any, *, path: Path) -> Scene:
    """Build and validate a scene from a decoded mesh-manifest document.

    Args:
        data: the decoded JSON (objects as :class:`~objnav_env.scene.io.schema.JsonObject`).
        path: the manifest file; mesh paths are relative to its folder.

    Raises:
        FieldError: anything wrong; the caller adds the file name.
    """
    S.check_header(data, MANIFEST_FORMAT, MANIFEST_VERSIONS)
    doc = MANIFEST(data, S.ROOT)
    entries = doc["meshes"]
    MANIFEST_MESHES.check(path, len(entries), "its count of meshes")
    objects = []
    for i, entry in enumerate(entries):
        where = S.join("meshes", i)
        contained(entry["file"], path.parent, source=f"{path}: {where}.file")
        ref = MeshRef(
            kind="file",
            path=entry["file"],
            scale=entry["scale"],
            up=entry["up"],
            node=entry["node"],
        )
        try:
            local = read_local_mesh(
                path.parent / entry["file"],
                node=entry["node"],
                scale=entry["scale"],
                up=entry["up"],
            )
        except MeshFileError as exc:
            raise S.FieldError(
                str(exc), S.join(where, "file" if exc.field == "path" else exc.field)
            ) from None
        objects.append(
            _placed_object(
                i + 1,
                entry["category"],
                ref,
                local,
                entry["position"],
                entry["yaw"],
                entry["appearance"],
                entry["room"],
            )
        )
    _require_floor(objects, "meshes", 'Add an entry with "category": "floor".')
    scene = Scene(
        name=doc["name"],
        seed=0,
        wall_height=doc["wall_height"],
        rooms=doc["rooms"],
        walls=(),
        doorways=(),
        objects=tuple(objects),
        lighting=doc["lighting"],
        source=str(path),
    )
    run_checks(scene, CheckContext(base_dir=path.parent, objects_field="meshes"))
    return scene


# --------------------------------------------------------------------------- single files
def category_from_name(name: str) -> str | None:
    """The category a node name starts with (``"Chair_01"`` → ``"chair"``), or None.

    The name must equal the category or continue with a non-letter
    (``wall.003``, ``sofa2``, ``bed-main``); matching ignores case.
    """
    lowered = name.lower()
    for category in sorted(S.OBJECT_CATEGORIES, key=len, reverse=True):
        if lowered == category or (
            lowered.startswith(category) and not lowered[len(category)].isalpha()
        ):
            return category
    return None


def scene_from_mesh_file(path: Path, *, up: str = "z") -> Scene:
    """Build and validate a scene from one mesh file.

    A glb/gltf file gives one object per node, named after its node (or, failing
    that, its geometry); an obj/ply/stl file gives one object named by the file stem.
    A node named ``floor...`` is required.

    Args:
        path: the mesh file.
        up: the file's up axis, "z" or "y".

    Raises:
        SceneError: unreadable file, unknown names, no floor, failed checks.
    """
    if up not in UP_TRANSFORMS:
        raise SceneError(
            f"unknown up axis {up!r}; use one of {', '.join(UP_TRANSFORMS)}", path=path, field="up"
        )
    try:
        _scene_of(path)
        info = path.stat()
        pieces = _pieces(str(path.resolve()), (info.st_mtime_ns, info.st_size))
    except MeshFileError as exc:
        raise SceneError(str(exc), path=path, field=S.ROOT) from None
    if not pieces:
        raise SceneError(f"mesh file {path} contains no triangles", path=path, field=S.ROOT)
    split = path.suffix.lower() in SPLIT_SUFFIXES
    named = (
        [(p[0], category_from_name(p[0]) or category_from_name(p[1])) for p in pieces]
        if split
        else [(None, category_from_name(path.stem))]
    )
    unknown = [name if split else path.name for name, category in named if category is None]
    if unknown:
        what = "node names" if split else "the file name"
        raise SceneError(
            f"cannot tell the category of {', '.join(map(repr, unknown))}: {what} must start with a category "
            f"name (e.g. 'chair_01', 'floor', 'wall.003'); known categories: {', '.join(S.OBJECT_CATEGORIES)}",
            path=path,
            field=S.ROOT,
        )
    objects, fields = [], []
    for i, (node, category) in enumerate(named):
        try:
            local = read_local_mesh(path, node=node, up=up)
        except MeshFileError as exc:
            raise SceneError(str(exc), path=path, field=S.ROOT) from None
        ref = MeshRef(kind="file", path=path.name, up=up, node=node)
        objects.append(
            _placed_object(i + 1, category, ref, local, (0.0, 0.0, 0.0), 0.0, None, None)
        )
        fields.append(f"node {node!r}" if node is not None else path.name)
    tops = [o.position[2] + o.size[2] for o in objects if o.category == "wall"]
    scene = Scene(
        name=path.stem,
        seed=0,
        wall_height=max(tops) if tops else DEFAULT_WALL_HEIGHT,
        rooms=(),
        walls=(),
        doorways=(),
        objects=tuple(objects),
        source=str(path),
    )
    try:
        _require_floor(objects, S.ROOT, "Name the floor geometry 'floor' (or 'floor_...').")
        run_checks(scene, CheckContext(base_dir=path.parent, object_fields=tuple(fields)))
    except S.FieldError as exc:
        raise SceneError(exc.message, path=path, field=exc.field) from None
    return scene


def relative_path(target: Path, start: Path) -> str:
    """``target`` relative to folder ``start`` with forward slashes (for JSON files)."""
    return Path(os.path.relpath(target.resolve(), start.resolve())).as_posix()
