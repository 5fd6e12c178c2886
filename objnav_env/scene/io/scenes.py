"""Reading and writing scene files.

A scene file is a JSON document ``{"format": "objnav_env.scene", "version": 1, ...}``
mirroring :class:`~objnav_env.scene.spec.Scene`; ``objnav_env/scene/SCHEMA.md``
documents every field, unit, frame and validation rule. :func:`load_scene` also
reads external mesh scenes: a mesh-manifest JSON (``"objnav_env.mesh_scene"``) or a
single .glb/.gltf/.obj/.ply/.stl file (see :mod:`objnav_env.scene.io.mesh_files`).

Loading is all-or-nothing: every problem raises
:class:`~objnav_env.scene.spec.SceneError` (a ``ValueError``) whose ``path`` is the
file and whose ``field`` is the JSON path of the offending value, e.g.
``objects[12].appearance.color`` (``$`` is the document as a whole).
"""

from __future__ import annotations

import dataclasses
import json
import numbers
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from objnav_env.core.limits import GZIP_ERRORS, JSON_MB, read_bounded
from objnav_env.scene.io import schema as S
from objnav_env.scene.io.checks import CheckContext, run_checks
from objnav_env.scene.io.mesh_files import (
    MANIFEST_FORMAT,
    SINGLE_SUFFIXES,
    SPLIT_SUFFIXES,
    load_object_mesh,
    relative_path,
    scene_from_manifest,
    scene_from_mesh_file,
)
from objnav_env.scene.spec import SCHEMA_VERSION, Lighting, MeshRef, Scene, SceneError

__all__ = [
    "SCENE_FORMAT",
    "SUPPORTED_VERSIONS",
    "load_object_mesh",
    "load_scene",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
]

SCENE_FORMAT = "objnav_env.scene"
#: Scene-file versions this code reads.
SUPPORTED_VERSIONS: tuple[int, ...] = (SCHEMA_VERSION,)
#: Decimals kept for floats written to scene files (0.1 mm, 1e-4 rad).
FLOAT_DECIMALS = 4
#: Arrays and objects whose one-line form fits in this many columns stay on one line.
_LINE_WIDTH = 96

SCENE_DOCUMENT = S.record(
    (
        *S.header(SCENE_FORMAT, SUPPORTED_VERSIONS),
        S.Field("name", S.string()),
        S.Field("seed", S.integer()),
        S.Field("wall_height", S.number(positive=True)),
        S.Field("rooms", S.array(S.ROOM)),
        S.Field("walls", S.array(S.WALL)),
        S.Field("doorways", S.array(S.DOORWAY)),
        S.Field("objects", S.array(S.OBJECT)),
        S.Field("lighting", S.LIGHTING, Lighting()),
    )
)


# --------------------------------------------------------------------------- dict form
def _encode(value: Any) -> Any:
    """Dataclasses → dicts in field order, tuples → lists, floats rounded."""
    if isinstance(value, MeshRef):
        names = (
            "kind",
            *S.MESH_KIND_FIELDS.get(value.kind, ("variant", "seed", "path", "scale", "up", "node")),
        )
        return {name: _encode(getattr(value, name)) for name in names}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _encode(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (tuple, list)):
        return [_encode(item) for item in value]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)  # numpy integers too
    return round(float(value), FLOAT_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0


def scene_to_dict(scene: Scene) -> dict:
    """The JSON-ready document of a scene (current format and version).

    Keys come in a fixed order; floats are rounded to :data:`FLOAT_DECIMALS`
    decimals; ``Scene.source`` is not written. The result is not validated (see
    :func:`save_scene`).
    """
    return {
        "format": SCENE_FORMAT,
        "version": SCHEMA_VERSION,
        "name": scene.name,
        "seed": _encode(scene.seed),
        "wall_height": _encode(scene.wall_height),
        "rooms": _encode(scene.rooms),
        "walls": _encode(scene.walls),
        "doorways": _encode(scene.doorways),
        "objects": _encode(scene.objects),
        "lighting": _encode(scene.lighting),
    }


def scene_from_dict(data: dict, *, path: str | Path | None = None) -> Scene:
    """Validate a decoded scene document and build the :class:`Scene`.

    Args:
        data: the decoded JSON document.
        path: the file it came from; named in errors, stored as ``Scene.source``
            and the base for relative mesh paths (the working directory if None).

    Raises:
        SceneError: the first problem found, with ``path`` and ``field`` set. The
            checks are listed in SCHEMA.md ("Validation").
    """
    base_dir = Path(path).parent if path is not None else Path.cwd()
    try:
        S.check_header(data, SCENE_FORMAT, SUPPORTED_VERSIONS)
        doc = SCENE_DOCUMENT(data, S.ROOT)
        scene = Scene(
            name=doc["name"],
            seed=doc["seed"],
            wall_height=doc["wall_height"],
            rooms=doc["rooms"],
            walls=doc["walls"],
            doorways=doc["doorways"],
            objects=doc["objects"],
            lighting=doc["lighting"],
            version=doc["version"],
            source=None if path is None else str(path),
        )
        run_checks(scene, CheckContext(base_dir=base_dir))
    except S.FieldError as exc:
        raise SceneError(exc.message, path=path, field=exc.field) from None
    return scene


# --------------------------------------------------------------------------- JSON text
def _render(value: Any, level: int) -> str:
    """Indented JSON (1 space per level) with short arrays/objects on one line."""
    inline = json.dumps(value, separators=(", ", ": "), allow_nan=False, ensure_ascii=False)
    if not isinstance(value, (dict, list)) or not value or len(inline) + level <= _LINE_WIDTH:
        return inline
    pad, inner = " " * level, " " * (level + 1)
    if isinstance(value, dict):
        items = [
            f"{inner}{json.dumps(k, ensure_ascii=False)}: {_render(v, level + 1)}"
            for k, v in value.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    return "[\n" + ",\n".join(inner + _render(v, level + 1) for v in value) + "\n" + pad + "]"


def decode_json(text: str, path: str | Path | None) -> Any:
    """Decode JSON strictly: NaN/Infinity and duplicate keys are kept as markers
    that validation rejects with the field's path; syntax errors name line/column.

    Raises:
        SceneError: the text is not JSON.
    """
    try:
        return json.loads(text, object_pairs_hook=S.JsonObject, parse_constant=S.NonFinite)
    except json.JSONDecodeError as exc:
        raise SceneError(
            f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}",
            path=path,
            field=S.ROOT,
        ) from None
    except RecursionError:
        raise SceneError("JSON is nested too deeply", path=path, field=S.ROOT) from None


def read_text(path: Path) -> str:
    """The file's UTF-8 text, gunzipped if it is gzip-compressed, within
    :data:`~objnav_env.core.limits.JSON_MB` (``OBJNAV_MAX_JSON_MB``): the one reader of scene,
    manifest, episode and Habitat documents.

    Raises:
        SceneError: missing, not a file, not valid gzip, not UTF-8 or unreadable (naming the file).
        UnsafeInputError: the file, or what it decompresses to, is over the cap (decompression
            stops there, so a gzip bomb costs at most the cap).
    """
    if not path.is_file():
        raise SceneError(
            "file not found" if not path.exists() else "not a file", path=path, field=S.ROOT
        )
    try:
        raw = read_bounded(path, JSON_MB)
    except GZIP_ERRORS as exc:
        raise SceneError(f"not a valid gzip file ({exc})", path=path, field=S.ROOT) from None
    except OSError as exc:
        raise SceneError(f"cannot read file: {exc.strerror}", path=path, field=S.ROOT) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(
            f"not UTF-8 text ({exc.reason} at byte {exc.start})", path=path, field=S.ROOT
        ) from None


def _rebase(scene: Scene, folder: Path) -> Scene:
    """The scene with relative mesh paths rewritten to be relative to ``folder``."""
    old = Path(scene.source).parent if scene.source else Path.cwd()
    if old.resolve() == folder.resolve():
        return scene
    objects = tuple(
        dataclasses.replace(
            obj, mesh=dataclasses.replace(obj.mesh, path=relative_path(old / obj.mesh.path, folder))
        )
        if obj.mesh.kind == "file" and obj.mesh.path and not Path(obj.mesh.path).is_absolute()
        else obj
        for obj in scene.objects
    )
    return dataclasses.replace(scene, objects=objects)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write a scene file (JSON, stable key order, floats rounded to 4 decimals).

    Relative mesh-file paths are rewritten relative to the new file's folder. The
    document is validated before writing, so an invalid scene never reaches disk,
    and the file is replaced atomically. Parent folders are created.

    Raises:
        SceneError: the scene would not load back (names ``path`` and the field),
            or ``path`` does not end in ``.json``.
    """
    target = Path(path)
    if target.suffix.lower() != ".json":
        raise SceneError(
            "scene files must end in '.json' so that load_scene can read them", path=target
        )
    data = scene_to_dict(_rebase(scene, target.parent))
    scene_from_dict(data, path=target)
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    temporary.write_text(_render(data, 0) + "\n", encoding="utf-8")
    os.replace(temporary, target)


# --------------------------------------------------------------------------- loading
def _manifest(data: Any, path: Path) -> Scene:
    try:
        return scene_from_manifest(data, path=path)
    except S.FieldError as exc:
        raise SceneError(exc.message, path=path, field=exc.field) from None


#: Loaders of JSON documents by their "format".
JSON_LOADERS: dict[str, Callable[[Any, Path], Scene]] = {
    SCENE_FORMAT: lambda data, path: scene_from_dict(data, path=path),
    MANIFEST_FORMAT: _manifest,
}
MESH_SUFFIXES: tuple[str, ...] = (*SPLIT_SUFFIXES, *SINGLE_SUFFIXES)


def load_scene(path: str | Path, *, up: str | None = None) -> Scene:
    """Load a scene file, a mesh manifest or a single mesh file.

    Args:
        path: a ``.json`` file (format ``objnav_env.scene`` or
            ``objnav_env.mesh_scene``) or a ``.glb``/``.gltf``/``.obj``/``.ply``/
            ``.stl`` mesh scene.
        up: up axis ("z" default, or "y") of a single mesh file; manifests give
            it per mesh, so it must be None for ``.json``.

    Returns:
        The validated scene, with ``source`` set to ``path``.

    Raises:
        SceneError: anything wrong with the file or what it references.
    """
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix in MESH_SUFFIXES:
        if not file.is_file():
            raise SceneError("file not found", path=file, field=S.ROOT)
        return scene_from_mesh_file(file, up=up or "z")
    if suffix != ".json":
        raise SceneError(
            f"unsupported file type {file.suffix!r}; load_scene reads .json, {', '.join(MESH_SUFFIXES)}",
            path=file,
        )
    if up is not None:
        raise SceneError(
            "'up' is only for single mesh files; in a manifest set \"up\" per mesh", path=file
        )
    data = decode_json(read_text(file), file)
    fmt = data.get("format") if isinstance(data, dict) else None
    if isinstance(data, dict) and not (isinstance(fmt, str) and fmt in JSON_LOADERS):
        problem = "missing field 'format'" if fmt is None else f"unknown format {fmt!r}"
        raise SceneError(
            f"{problem}; expected one of {', '.join(map(repr, JSON_LOADERS))}",
            path=file,
            field="format",
        )
    return JSON_LOADERS.get(fmt, JSON_LOADERS[SCENE_FORMAT])(data, file)
