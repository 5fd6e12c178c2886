"""In-memory scene description: rooms, walls, objects, lighting.

A :class:`Scene` is plain data. It is what a scene JSON file holds (see
``objnav_env/scene/SCHEMA.md``) and what the generator produces; meshes are
rebuilt from it deterministically by :mod:`objnav_env.scene.meshes`.

Frames and units: world frame, z up, metres, yaw in radians counter-clockwise
from +x. The floor is the plane z = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

SCHEMA_VERSION = 1

#: Procedural texture names understood by the renderer (see ``sim/textures.py``).
TEXTURES: tuple[str, ...] = ("plain", "noise", "stripes", "checker", "wood", "speckle", "tiles")


class SceneError(ValueError):
    """A scene or episode file is malformed or inconsistent.

    The message names the file and the offending field, e.g.
    ``scenes/val/apt_003.json: objects[4].size: expected 3 positive numbers``.
    """

    def __init__(self, message: str, *, path: str | Path | None = None, field: str | None = None):
        self.path = None if path is None else str(path)
        self.field = field
        prefix = ""
        if self.path is not None:
            prefix += f"{self.path}: "
        if field:
            prefix += f"{field}: "
        super().__init__(prefix + message)


@dataclass(frozen=True)
class Appearance:
    """How a surface looks.

    Attributes:
        color: base RGB colour, each channel in [0, 1].
        texture: one of :data:`TEXTURES`.
        texture_seed: seed of the procedural texture pattern.
        texture_scale: size of one texture tile on the surface, metres.
    """

    color: tuple[float, float, float]
    texture: str = "plain"
    texture_seed: int = 0
    texture_scale: float = 1.0


@dataclass(frozen=True)
class MeshRef:
    """Where an object's geometry comes from.

    ``kind == "procedural"``: built by :func:`objnav_env.scene.furniture.catalog.build_parts`
    from ``(category, variant, size, seed)``.
    ``kind == "file"``: a mesh file (obj/glb/gltf/ply/stl) read through trimesh; ``path``
    is relative to the scene file's folder. The file's geometry (only node ``node`` of
    a glb/gltf scene if given, else all of it) is scaled by ``scale``, turned z-up if
    it was authored ``up == "y"``, then shifted so that the centre of its bounding-box
    footprint at its lowest point is the local origin -- the same convention as
    procedural objects, so ``size`` is the extents of that local mesh. Get it with
    :func:`objnav_env.scene.io.scenes.load_object_mesh`; the object's pose places it.

    Attributes:
        kind: "procedural" or "file".
        variant: procedural shape variant.
        seed: procedural shape seed.
        path: mesh file (kind "file").
        scale: uniform scale applied to the file's coordinates (kind "file").
        up: the file's up axis, "z" or "y" (kind "file"); "y" is rotated to z up.
        node: name of one node/geometry of a glb/gltf scene, or None for the whole file.
    """

    kind: str
    variant: int = 0
    seed: int = 0
    path: str | None = None
    scale: float = 1.0
    up: str = "z"
    node: str | None = None


@dataclass(frozen=True)
class ObjectSpec:
    """One object instance.

    Attributes:
        instance_id: unique positive id within the scene (also the segmentation id).
        category: a name from :data:`objnav_env.core.categories.CATEGORIES` (not ``void``).
        position: (x, y, z) of the object's local origin in the world frame, metres;
            procedural objects have their origin at the centre of their footprint on
            the bottom face, so z is the height they stand on (0 on the floor).
        yaw: rotation about +z, radians.
        size: (x, y, z) extents of the axis-aligned box of the object in its local
            frame, metres.
        mesh: geometry reference.
        appearance: colour and texture.
        room: index into ``Scene.rooms`` of the room it stands in, or None.
    """

    instance_id: int
    category: str
    position: tuple[float, float, float]
    yaw: float
    size: tuple[float, float, float]
    mesh: MeshRef
    appearance: Appearance
    room: int | None = None


@dataclass(frozen=True)
class Room:
    """An axis-aligned rectangular room.

    Attributes:
        room_type: one of :data:`objnav_env.core.categories.ROOM_TYPES`.
        bounds: (xmin, ymin, xmax, ymax) of its floor, world frame, metres (inner
            faces of its walls).
        floor: appearance of its floor.
    """

    room_type: str
    bounds: tuple[float, float, float, float]
    floor: Appearance


@dataclass(frozen=True)
class Wall:
    """A straight wall segment: a box from ``start`` to ``end`` (x, y in metres).

    Attributes:
        start: (x, y) of one end of the wall's centre line.
        end: (x, y) of the other end.
        thickness: metres.
        height: metres (from the floor).
        appearance: colour and texture.
    """

    start: tuple[float, float]
    end: tuple[float, float]
    thickness: float
    height: float
    appearance: Appearance


@dataclass(frozen=True)
class Doorway:
    """An opening between two rooms (the wall has a gap there; frames are objects).

    Attributes:
        rooms: the indices of the two rooms it connects.
        center: (x, y) of the opening's centre, metres.
        width: clear width of the opening, metres.
        axis: "x" if the wall it pierces runs along x, else "y".
    """

    rooms: tuple[int, int]
    center: tuple[float, float]
    width: float
    axis: str


@dataclass(frozen=True)
class Lighting:
    """Light for the renderer (pybullet ``getCameraImage`` light arguments).

    Attributes:
        direction: (x, y, z) direction towards the light, world frame.
        color: RGB in [0, 1].
        ambient: ambient coefficient in [0, 1].
        diffuse: diffuse coefficient in [0, 1].
        specular: specular coefficient in [0, 1].
    """

    direction: tuple[float, float, float] = (0.3, 0.2, 1.0)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.6
    diffuse: float = 0.35
    specular: float = 0.05


@dataclass(frozen=True)
class Scene:
    """A whole apartment.

    Attributes:
        name: unique scene name (the file stem in the shipped dataset).
        seed: generator seed (0 for external scenes).
        wall_height: metres.
        rooms: the rooms; for external mesh scenes this may be empty and the floor
            comes from objects of category ``floor``.
        walls: wall segments (external scenes use objects of category ``wall``).
        doorways: openings between rooms.
        objects: every object instance, furniture and structure alike.
        lighting: renderer light.
        version: schema version the scene was written with.
        source: file the scene was loaded from, if any (not serialised).
    """

    name: str
    seed: int
    wall_height: float
    rooms: tuple[Room, ...]
    walls: tuple[Wall, ...]
    doorways: tuple[Doorway, ...]
    objects: tuple[ObjectSpec, ...]
    lighting: Lighting = field(default_factory=Lighting)
    version: int = SCHEMA_VERSION
    source: str | None = field(default=None, compare=False)

    def objects_of(self, category: str) -> tuple[ObjectSpec, ...]:
        """The object instances of one category."""
        return tuple(obj for obj in self.objects if obj.category == category)

    @property
    def area(self) -> float:
        """Total room floor area, square metres."""
        return float(
            sum((r.bounds[2] - r.bounds[0]) * (r.bounds[3] - r.bounds[1]) for r in self.rooms)
        )
