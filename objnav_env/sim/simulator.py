"""The PyBullet simulator: one DIRECT client per env, static scene bodies, a camera.

This package is the only place that imports pybullet. The robot is not a pybullet
body: its kinematics and collisions live on the navigation grid (see
:mod:`objnav_env.task.robot`); pybullet renders frames and answers ray and contact
queries.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from objnav_env.core.categories import CATEGORY_INDEX
from objnav_env.core.frame import CameraPose, Frame, camera_axes
from objnav_env.scene.meshes import Part
from objnav_env.scene.spec import Appearance, Lighting
from objnav_env.sim.camera import RENDERER_NAMES, CameraConfig
from objnav_env.sim.culling import Frustum, VisibilityCuller
from objnav_env.sim.gl_renderer import GLMesh, GLRenderer
from objnav_env.sim.obj_files import box_uvs, write_obj
from objnav_env.sim.quiet import native_output_silenced
from objnav_env.sim.references import call_releasing_references
from objnav_env.sim.textures import SEEDS_PER_TEXTURE, TEXTURE_SIZE, texture_file, texture_image

with native_output_silenced((1, 2)):  # pybullet prints its build time on import
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

#: pybullet's renderer of each pybullet-drawn name in :data:`~objnav_env.sim.camera.RENDERER_NAMES`
#: (``"gl"`` is drawn by :mod:`objnav_env.sim.gl_renderer`, outside pybullet).
RENDERERS: dict[str, int] = {
    "tiny": pybullet.ER_TINY_RENDERER,
    "egl": pybullet.ER_BULLET_HARDWARE_OPENGL,
}
assert set(RENDERERS) | {"auto", "gl"} == set(RENDERER_NAMES)


#: Near and far planes of the render, metres (depth outside min/max_depth is dropped after).
_NEAR, _FAR = 0.05, 12.0
_RAY_BATCH = 8192


def _texture_folder() -> Path:
    folder = (
        Path(tempfile.gettempdir())
        / f"objnav_env_textures_{os.getuid() if hasattr(os, 'getuid') else 0}"
    )
    folder.mkdir(parents=True, exist_ok=True)
    return folder


class Simulator:
    """A pybullet DIRECT client holding one static scene and rendering a camera.

    Args:
        camera: camera settings.
        renderer: ``"gl"`` (one OpenGL pass, :mod:`objnav_env.sim.gl_renderer`; pybullet then
            holds only collision shapes), ``"tiny"`` (pybullet's TinyRenderer, the reference)
            or ``"egl"`` (pybullet's eglRenderer plugin). Resolve ``"auto"`` first with
            :func:`objnav_env.sim.gl_renderer.resolve_renderer`.
        culling: before each TinyRenderer :meth:`render`, make the bodies the camera provably
            cannot see (outside the frustum or behind walls, :mod:`objnav_env.sim.culling`)
            fully transparent, which TinyRenderer skips. Frames are identical; ray and contact
            queries are unaffected (they do not look at colours). Ignored by the others.

    Raises:
        objnav_env.sim.gl_renderer.GLUnavailableError: ``renderer="gl"`` where no OpenGL
            context can be made (the message names what to install).
    """

    def __init__(
        self, camera: CameraConfig = CameraConfig(), renderer: str = "tiny", culling: bool = True
    ) -> None:
        if renderer not in RENDERER_NAMES or renderer == "auto":
            known = ", ".join(name for name in RENDERER_NAMES if name != "auto")
            raise ValueError(f"unknown renderer {renderer!r}; known: {known}")
        self.camera = camera
        self.renderer = renderer
        self.intrinsics = camera.intrinsics
        self._client: BulletClient | None = None
        self._egl_plugin = -1
        self._mesh_folder: Path | None = None
        self._scene_folder = Path()
        self._gl: GLRenderer | None = (
            GLRenderer(camera.width, camera.height) if renderer == "gl" else None
        )
        self._connect()
        if renderer == "egl":
            self._mesh_folder = Path(tempfile.mkdtemp(prefix="objnav_env_meshes_"))
        self._projection = self._client.computeProjectionMatrixFOV(
            fov=float(np.rad2deg(self.intrinsics.vfov_rad)),
            aspect=camera.width / camera.height,
            nearVal=_NEAR,
            farVal=_FAR,
        )
        self._lighting = Lighting()
        self._textures: dict[tuple[str, int], int] = {}
        # Segmentation look-up tables indexed by body unique id + 1 (background is -1).
        self._category_lut = np.zeros(1, dtype=np.uint8)
        self._instance_lut = np.zeros(1, dtype=np.int32)
        self._robot_probe = -1
        self.culling = culling
        self._culler = VisibilityCuller(np.zeros((0, 6)), [])
        self._bodies = np.zeros(0, dtype=np.int64)
        self._colors: list[list[float]] = []
        self._hidden = np.zeros(0, dtype=bool)

    # ----------------------------------------------------------------- lifecycle
    def _connect(self) -> None:
        with native_output_silenced():  # pybullet prints argv[0]= per client (and EGL its device)
            self._client = BulletClient(connection_mode=pybullet.DIRECT)
            if self.renderer == "egl":
                self._client.setPhysicsEngineParameter(enableFileCaching=0)
                self._load_egl()

    def _load_egl(self) -> None:
        import pkgutil

        loader = pkgutil.get_loader("eglRenderer")
        if loader is None:
            raise RuntimeError(
                "renderer='egl' needs pybullet's eglRenderer plugin, which was not found"
            )
        self._egl_plugin = self.client.loadPlugin(loader.get_filename(), "_eglRendererPlugin")
        if self._egl_plugin < 0:
            raise RuntimeError(
                "pybullet could not load the eglRenderer plugin (is EGL/Mesa installed?)"
            )

    @property
    def client(self) -> BulletClient:
        if self._client is None:
            raise RuntimeError("the simulator is closed")
        return self._client

    @property
    def closed(self) -> bool:
        return self._client is None

    def close(self) -> None:
        """Disconnect the client; safe to call twice."""
        gl = getattr(self, "_gl", None)
        if gl is not None:
            gl.close()
            self._gl = None
        folder = getattr(self, "_mesh_folder", None)
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
            self._mesh_folder = None
        client = getattr(self, "_client", None)  # absent if __init__ failed early
        if client is not None:
            try:
                client.disconnect()  # BulletClient forgets its id, so its finaliser is a no-op
            except pybullet.error:
                pass
            self._client = None

    def __del__(self) -> None:  # pragma: no cover - depends on GC timing
        self.close()

    # --------------------------------------------------------------------- scene
    def load(self, parts: Sequence[Part], lighting: Lighting = Lighting()) -> None:
        """Replace the current scene by ``parts`` (static bodies, one per instance and look).

        ``resetSimulation`` frees all previous shapes (removing bodies one by one leaks); the
        mesh lists handed to pybullet are released by :mod:`objnav_env.sim.references`.
        """
        if self.renderer == "egl" and self._bodies.size:
            # The eglRenderer plugin keeps drawing meshes of a reset scene; a new client drops them.
            self.client.disconnect()
            self._connect()
        client = self.client
        client.resetSimulation()
        if self._mesh_folder is not None:
            # The plugin caches meshes by file path for the life of the process: every scene
            # gets paths never used before (fresh folder), or it would draw the old meshes.
            for old in self._mesh_folder.iterdir():
                shutil.rmtree(old, ignore_errors=True)
            self._scene_folder = Path(tempfile.mkdtemp(dir=self._mesh_folder))
        self._textures.clear()
        self._lighting = lighting
        groups: dict[tuple[int, str, Appearance], list[np.ndarray]] = {}
        for part in parts:
            groups.setdefault((part.instance_id, part.category, part.appearance), []).append(
                np.asarray(part.mesh.triangles, dtype=np.float64)
            )
        categories, instances = [0], [0]
        bodies, boxes, colors = [], [], []
        soup: list[tuple[np.ndarray, Appearance, int]] = []
        for (instance_id, category, appearance), triangle_sets in groups.items():
            triangles = np.concatenate(triangle_sets)
            body = self._create_body(triangles, appearance)
            soup.append((triangles, appearance, body + 1))
            while len(categories) <= body + 1:
                categories.append(0)
                instances.append(0)
            categories[body + 1] = CATEGORY_INDEX[category]
            instances[body + 1] = instance_id
            points = triangles.reshape(-1, 3)
            bodies.append(body)
            colors.append([*appearance.color, 1.0])
            boxes.append(np.concatenate([points.min(axis=0), points.max(axis=0)]))
        self._category_lut = np.asarray(categories, dtype=np.uint8)
        self._instance_lut = np.asarray(instances, dtype=np.int32)
        self._robot_probe = -1
        self._bodies = np.asarray(bodies, dtype=np.int64)
        self._colors = colors
        self._hidden = np.zeros(len(bodies), dtype=bool)
        self._culler = VisibilityCuller.for_scene(parts, np.asarray(boxes).reshape(-1, 6))
        if self._gl is not None:
            self._gl.load(*_gl_scene(soup), lighting)

    def _texture(self, appearance: Appearance) -> int:
        key = (appearance.texture, appearance.texture_seed % SEEDS_PER_TEXTURE)
        if key not in self._textures:
            path = texture_file(appearance.texture, appearance.texture_seed, _texture_folder())
            self._textures[key] = self.client.loadTexture(str(path))
        return self._textures[key]

    def _create_body(self, triangles: np.ndarray, appearance: Appearance) -> int:
        client = self.client
        vertices = triangles.reshape(-1, 3)
        indices = np.arange(len(vertices), dtype=np.int32)
        collision = call_releasing_references(
            client.createCollisionShape,
            pybullet.GEOM_MESH,
            vertices=vertices.tolist(),
            indices=indices.tolist(),
        )
        if (
            self._gl is not None
        ):  # drawn by the GL renderer: pybullet needs only the collision shape
            return client.createMultiBody(baseMass=0, baseCollisionShapeIndex=collision)
        normals = _face_normals(triangles)
        rgba = [*appearance.color, 1.0]
        uvs = box_uvs(triangles, appearance.texture_scale)
        if self._mesh_folder is not None:
            # The eglRenderer plugin only draws meshes it can read from a file.
            path = self._scene_folder / f"body_{len(os.listdir(self._scene_folder))}.obj"
            write_obj(path, vertices, uvs, np.repeat(normals, 3, axis=0))
            visual = client.createVisualShape(
                pybullet.GEOM_MESH, fileName=str(path), rgbaColor=rgba
            )
        else:
            visual = call_releasing_references(
                client.createVisualShape,
                pybullet.GEOM_MESH,
                vertices=vertices.tolist(),
                indices=indices.tolist(),
                uvs=uvs.tolist(),
                normals=np.repeat(normals, 3, axis=0).tolist(),
                rgbaColor=rgba,
            )
        body = client.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual
        )
        if appearance.texture != "plain":
            client.changeVisualShape(
                body, -1, textureUniqueId=self._texture(appearance), rgbaColor=rgba
            )
        return body

    # -------------------------------------------------------------------- camera
    def camera_pose(self, x: float, y: float, yaw: float) -> CameraPose:
        """Camera pose of a robot at world (x, y) metres heading ``yaw`` radians."""
        return CameraPose(
            (float(x), float(y), self.camera.mount_height),
            float(yaw),
            np.deg2rad(self.camera.pitch_deg),
        )

    def view_matrix(self, x: float, y: float, yaw: float) -> tuple[float, ...]:
        """The pybullet view matrix of the camera of a robot at world (x, y) m, heading ``yaw`` rad."""
        pose = self.camera_pose(x, y, yaw)
        eye = np.asarray(pose.position)
        _, down, forward = camera_axes(pose.yaw, pose.pitch)
        return self.client.computeViewMatrix(
            eye.tolist(), (eye + forward).tolist(), (-down).tolist()
        )

    def frustum(self, x: float, y: float, yaw: float) -> Frustum:
        """The view volume of the camera of a robot at world (x, y) metres, heading ``yaw`` rad."""
        pose = self.camera_pose(x, y, yaw)
        intrinsics = self.intrinsics
        # 2 % wider than the image so that pixel-centre rounding never matters.
        return Frustum(
            position=pose.position,
            yaw=pose.yaw,
            pitch=pose.pitch,
            tan_half_h=1.02 * intrinsics.width / (2 * intrinsics.fx),
            tan_half_v=1.02 * intrinsics.height / (2 * intrinsics.fy),
            near=_NEAR,
            far=np.inf,
        )

    def _hide(self, hidden: np.ndarray) -> None:
        """Make the bodies flagged in ``hidden`` transparent and the others opaque again."""
        client = self.client
        for index in np.flatnonzero(hidden != self._hidden):
            color = [*self._colors[index][:3], 0.0] if hidden[index] else self._colors[index]
            client.changeVisualShape(int(self._bodies[index]), -1, rgbaColor=color)
        self._hidden = hidden.copy()

    @property
    def hidden(self) -> np.ndarray:
        """(B,) bool copy: which scene bodies the last render culled (in load order)."""
        return self._hidden.copy()

    def set_hidden(self, hidden: np.ndarray) -> None:
        """Cull exactly the bodies flagged in ``hidden`` (e.g. to restore :attr:`hidden`)."""
        self._hide(np.asarray(hidden, dtype=bool))

    def show_all(self) -> None:
        """Make every culled body visible again (the whole scene renders)."""
        if self._hidden.any():
            self._hide(np.zeros_like(self._hidden))

    def raw_render(self, view: tuple[float, ...]) -> tuple:
        """The bare ``getCameraImage`` call with this camera, renderer and scene light
        (of the bodies shown now: call :meth:`show_all` first for the whole scene)."""
        light = self._lighting
        return self.client.getCameraImage(
            self.camera.width,
            self.camera.height,
            viewMatrix=view,
            projectionMatrix=self._projection,
            renderer=RENDERERS[self.renderer],
            lightDirection=list(light.direction),
            lightColor=list(light.color),
            lightAmbientCoeff=light.ambient,
            lightDiffuseCoeff=light.diffuse,
            lightSpecularCoeff=light.specular,
            shadow=int(self.camera.shadows),
        )

    def render(self, x: float, y: float, yaw: float) -> Frame:
        """Render the camera of a robot at world (x, y) metres, heading ``yaw`` radians."""
        if self._gl is not None:
            rgb, depth, body = self._gl.render(self.view_matrix(x, y, yaw), self._projection)
            return self._frame(rgb, depth, body, x, y, yaw)
        width, height = self.camera.width, self.camera.height
        if self.culling and self.renderer == "tiny":
            self._hide(self._culler.hidden(self.frustum(x, y, yaw)))
        else:
            self.show_all()
        _, _, rgba, depth_buffer, segmentation = self.raw_render(self.view_matrix(x, y, yaw))
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()
        buffer = np.asarray(depth_buffer, dtype=np.float32).reshape(height, width)
        depth = (_FAR * _NEAR / (_FAR - (_FAR - _NEAR) * buffer)).astype(np.float32)
        body = self._lut_index(np.asarray(segmentation, dtype=np.int64).reshape(height, width))
        return self._frame(rgb, depth, body, x, y, yaw)

    def _frame(
        self, rgb: np.ndarray, depth: np.ndarray, body: np.ndarray, x: float, y: float, yaw: float
    ) -> Frame:
        """The frame of a render: depth invalid (0) off the scene and outside the camera's
        depth range; categories and instances looked up from the body index."""
        depth[body == 0] = 0.0
        depth[(depth < self.camera.min_depth) | (depth > self.camera.max_depth)] = 0.0
        return Frame(
            rgb=rgb,
            depth=depth,
            semantic=self._category_lut[body],
            instance=self._instance_lut[body],
            pose=self.camera_pose(x, y, yaw),
            intrinsics=self.intrinsics,
        )

    # ------------------------------------------------------------------- queries
    def first_hit_instances(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Instance id of the first thing each ray hits (0 for structure or nothing).

        Args:
            origins: (N, 3) ray starts, world frame, metres.
            targets: (N, 3) ray ends, world frame, metres.
        """
        origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        targets = np.asarray(targets, dtype=np.float64).reshape(-1, 3)
        hits = np.zeros(len(origins), dtype=np.int32)
        for start in range(0, len(origins), _RAY_BATCH):
            stop = start + _RAY_BATCH
            results = self.client.rayTestBatch(
                origins[start:stop].tolist(), targets[start:stop].tolist()
            )
            bodies = self._lut_index(np.array([r[0] for r in results], dtype=np.int64))
            hits[start:stop] = self._instance_lut[bodies]
        return hits

    def _lut_index(self, body_ids: np.ndarray) -> np.ndarray:
        """Index into the look-up tables: body id + 1, and 0 for anything unknown."""
        index = body_ids + 1
        index[(index < 0) | (index >= len(self._category_lut))] = 0
        return index

    def robot_contacts(
        self, x: float, y: float, radius: float, height: float, lift: float = 0.03
    ) -> list[int]:
        """Body ids a robot cylinder at world (x, y) would touch (a test oracle).

        The cylinder spans z in ``[lift, height]`` metres so that it does not touch the floor.
        """
        client = self.client
        length = height - lift
        if self._robot_probe < 0:
            shape = client.createCollisionShape(
                pybullet.GEOM_CYLINDER, radius=radius, height=length
            )
            self._robot_probe = client.createMultiBody(
                0, shape, -1, basePosition=[x, y, lift + length / 2]
            )
        client.resetBasePositionAndOrientation(
            self._robot_probe, [x, y, lift + length / 2], [0, 0, 0, 1]
        )
        touching = set()
        for body in range(client.getNumBodies()):
            uid = client.getBodyUniqueId(body)
            if uid == self._robot_probe:
                continue
            if client.getClosestPoints(self._robot_probe, uid, distance=0.0):
                touching.add(uid)
        # Park the probe far below the floor so rays and renders never meet it.
        client.resetBasePositionAndOrientation(self._robot_probe, [0, 0, -100], [0, 0, 0, 1])
        return sorted(touching)


def _face_normals(triangles: np.ndarray) -> np.ndarray:
    """(T, 3) unit normals of (T, 3, 3) triangles (right-handed vertex order)."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)


def _gl_scene(bodies: Sequence[tuple[np.ndarray, Appearance, int]]) -> tuple[GLMesh, np.ndarray]:
    """The GL renderer's mesh and texture layers of ``(triangles, appearance, lut_index)``
    bodies: the same triangles, UVs, colours and (pooled) textures pybullet is given."""
    layers: dict[tuple[str, int], int] = {("plain", 0): 0}
    images = [np.full((TEXTURE_SIZE, TEXTURE_SIZE, 3), 255, dtype=np.uint8)]
    arrays: dict[str, list[np.ndarray]] = {
        key: [] for key in ("positions", "normals", "uvs", "colors", "layers", "bodies")
    }
    for triangles, appearance, lut_index in bodies:
        count = 3 * len(triangles)
        layer = 0
        if appearance.texture != "plain":
            key = (appearance.texture, appearance.texture_seed % SEEDS_PER_TEXTURE)
            if key not in layers:
                layers[key] = len(images)
                images.append(texture_image(*key)[::-1])  # TinyRenderer reads the rows bottom-up
            layer = layers[key]
        arrays["positions"].append(triangles.reshape(-1, 3))
        arrays["normals"].append(np.repeat(_face_normals(triangles), 3, axis=0))
        arrays["uvs"].append(box_uvs(triangles, appearance.texture_scale))
        arrays["colors"].append(np.tile(np.asarray(appearance.color, dtype=np.float64), (count, 1)))
        arrays["layers"].append(np.full(count, layer, dtype=np.float64))
        arrays["bodies"].append(np.full(count, lut_index, dtype=np.int64))
    mesh = GLMesh(
        **{
            key: np.concatenate(values).astype(np.int32 if key == "bodies" else np.float32)
            for key, values in arrays.items()
        }
    )
    return mesh, np.stack(images)
