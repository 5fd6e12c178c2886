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

from objnav_env.scene.dataset.habitat.assets import (
    SemanticObject,
    export_scene_assets,
    scene_semantic_groups,
    semantic_color,
    write_scene_dataset_config,
)
from objnav_env.scene.dataset.habitat.export import export_habitat
from objnav_env.scene.dataset.habitat.frames import (
    CONTENT_DIR,
    HABITAT_FRONT,
    HABITAT_SUFFIX,
    HABITAT_UP,
    MESH_SUFFIX,
    POSITION_DIGITS,
    QUATERNION_TOLERANCE,
    ROTATION_DIGITS,
    SCENE_DATASET_CONFIG,
    SCENE_EXTENSIONS,
    SCENE_ID_PREFIX,
    SCENE_ID_SEPARATOR,
    SCENES_DIR,
    SEMANTIC_HEADER,
    SEMANTIC_MESH_SUFFIX,
    SEMANTIC_TEXT_SUFFIX,
    STAGE_CONFIG_SUFFIX,
    TO_HABITAT,
    VIEW_POINT_IOU,
    category_maps,
    from_habitat_position,
    habitat_scene_id,
    quaternion_to_yaw,
    scene_name,
    to_habitat_position,
    wrap_angle,
    yaw_to_quaternion,
)
from objnav_env.scene.dataset.habitat.importer import import_habitat

__all__ = [
    "CONTENT_DIR",
    "HABITAT_FRONT",
    "HABITAT_SUFFIX",
    "HABITAT_UP",
    "MESH_SUFFIX",
    "POSITION_DIGITS",
    "QUATERNION_TOLERANCE",
    "ROTATION_DIGITS",
    "SCENES_DIR",
    "SCENE_DATASET_CONFIG",
    "SCENE_EXTENSIONS",
    "SCENE_ID_PREFIX",
    "SCENE_ID_SEPARATOR",
    "SEMANTIC_HEADER",
    "SEMANTIC_MESH_SUFFIX",
    "SEMANTIC_TEXT_SUFFIX",
    "STAGE_CONFIG_SUFFIX",
    "SemanticObject",
    "TO_HABITAT",
    "VIEW_POINT_IOU",
    "category_maps",
    "export_habitat",
    "export_scene_assets",
    "from_habitat_position",
    "habitat_scene_id",
    "import_habitat",
    "quaternion_to_yaw",
    "scene_name",
    "scene_semantic_groups",
    "semantic_color",
    "to_habitat_position",
    "wrap_angle",
    "write_scene_dataset_config",
    "yaw_to_quaternion",
]
