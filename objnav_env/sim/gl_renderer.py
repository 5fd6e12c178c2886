"""A one-pass OpenGL renderer: colour, metric depth and body ids in a single draw.

The scene is one vertex buffer (every triangle of every body, unshared vertices with flat
normals, exactly the triangles pybullet holds) and one texture array (every procedural
texture the scene uses, one layer each, layer 0 plain white). One draw per frame writes three
render targets, read back as numpy arrays:

- colour: TinyRenderer's shading model (ambient plus clamped diffuse and specular, texel ×
  surface colour × light colour, with its truncations to 8 bits), so that frames look the
  same as the reference renderer's;
- depth: the distance along the optical axis, metres, float32, written by the shader (no
  depth-buffer round trip);
- body: the index into the simulator's category / instance look-up tables (0 = nothing).

The camera uses pybullet's own view and projection matrices (column-major, as GL reads
them), with the image's y axis flipped in clip space so that row 0 is the top of the image,
as in pybullet's images, and no copy is needed on readback.

The context is a headless EGL context from ``glcontext`` (Mesa's llvmpipe on a CPU, the GPU's
driver where there is one). Nothing here imports pybullet.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass

import numpy as np

from objnav_env.scene.spec import Lighting
from objnav_env.sim.textures import TEXTURE_SIZE

_VERTEX_SHADER = """
#version 330
uniform mat4 view;
uniform mat4 projection;
uniform vec2 pixel_offset;
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec3 in_color;
in float in_layer;
in int in_body;
out vec3 v_normal;
out vec2 v_uv;
flat out vec3 v_color;
flat out float v_layer;
flat out int v_body;
out float v_depth;
void main() {
    vec4 eye = view * vec4(in_position, 1.0);
    v_depth = -eye.z;
    v_normal = in_normal;
    v_uv = in_uv;
    v_color = in_color;
    v_layer = in_layer;
    v_body = in_body;
    gl_Position = projection * eye;
    gl_Position.xy += pixel_offset * gl_Position.w;
}
"""

# TinyRenderer's shading as pybullet 3.2.7 draws it (measured against it: tests/sim/test_gl_renderer.py):
# intensity = ambient + (diffuse * n.l + specular * max(r.z, 0)^2) * light colour per channel, with r
# the light reflected about the normal in the world frame; texel × intensity and × surface colour
# are each truncated to integers, and only the result is clamped to 255.
_FRAGMENT_SHADER = """
#version 330
uniform sampler2DArray textures;
uniform vec3 light_direction;
uniform vec3 light_color;
uniform float ambient;
uniform float diffuse_coefficient;
uniform float specular_coefficient;
in vec3 v_normal;
in vec2 v_uv;
flat in vec3 v_color;
flat in float v_layer;
flat in int v_body;
in float v_depth;
layout(location = 0) out vec4 out_color;
layout(location = 1) out float out_depth;
layout(location = 2) out int out_body;
void main() {
    vec3 n = normalize(v_normal);
    vec3 l = light_direction;
    vec3 reflected = normalize(n * (2.0 * dot(n, l)) - l);
    float specular = max(reflected.z, 0.0);
    float diffuse = max(0.0, dot(n, l));
    vec3 intensity = ambient + (diffuse * diffuse_coefficient + specular * specular * specular_coefficient) * light_color;
    vec3 texel = floor(texture(textures, vec3(fract(v_uv), v_layer)).rgb * 255.0 + 0.5);
    vec3 c = min(floor(floor(texel * intensity) * v_color), 255.0);
    out_color = vec4(c / 255.0, 1.0);
    out_depth = v_depth;
    out_body = v_body;
}
"""


class GLUnavailableError(RuntimeError):
    """No headless OpenGL context can be made (moderngl, glcontext or EGL / Mesa missing)."""


#: What to install when no context can be made (Debian / Ubuntu package names).
INSTALL_HINT = (
    "renderer='gl' needs the Python packages moderngl and glcontext (pip install moderngl) and an "
    "EGL driver: on Debian / Ubuntu `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` "
    "(Mesa's llvmpipe renders on the CPU); scripts/setup.sh checks both"
)


#: Mesa's llvmpipe rasterises with this many helper threads unless ``LP_NUM_THREADS`` is set
#: before the first context: none, i.e. in the calling thread. Its helper threads do not
#: survive ``fork``, so a forked child (``AsyncVectorEnv``'s default on Linux, after the parent
#: made an env for the spaces) would hang on its first frame; and one thread per env worker
#: cannot oversubscribe the cores. One env alone on an idle machine draws faster with
#: ``LP_NUM_THREADS=2`` (docs/performance.md), at the cost of fork safety.
DEFAULT_LLVMPIPE_THREADS = "0"


def create_context():
    """A headless OpenGL 3.3 context (moderngl over EGL).

    Raises:
        GLUnavailableError: naming what to install when moderngl, glcontext or EGL is missing.
    """
    os.environ.setdefault("LP_NUM_THREADS", DEFAULT_LLVMPIPE_THREADS)
    try:
        import moderngl
    except ImportError as error:
        raise GLUnavailableError(f"{INSTALL_HINT} ({error})") from None
    try:
        return moderngl.create_context(standalone=True, backend="egl", require=330)
    except Exception as error:  # glcontext raises plain Exceptions for a missing libEGL / driver
        raise GLUnavailableError(f"{INSTALL_HINT} (EGL said: {error})") from None


@dataclass(frozen=True)
class GLMesh:
    """The scene as one unshared-vertex triangle soup (V = 3 × triangles).

    Attributes:
        positions: (V, 3) float32 world-frame vertices, metres.
        normals: (V, 3) float32 unit face normals, world frame.
        uvs: (V, 2) float32 texture coordinates (tiles; the shader wraps them).
        colors: (V, 3) float32 surface RGB in [0, 1].
        layers: (V,) float32 texture-array layer (0 = plain white).
        bodies: (V,) int32 look-up-table index of the body the vertex belongs to (≥ 1).
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    colors: np.ndarray
    layers: np.ndarray
    bodies: np.ndarray

    def interleaved(self) -> bytes:
        """The vertex buffer: 3f position, 3f normal, 2f uv, 3f colour, 1f layer, 1i body."""
        floats = np.concatenate(
            [self.positions, self.normals, self.uvs, self.colors, self.layers[:, None]], axis=1
        ).astype(np.float32)
        record = np.empty(len(floats), dtype=[("f", np.float32, 12), ("i", np.int32)])
        record["f"] = floats
        record["i"] = self.bodies
        return record.tobytes()


class GLRenderer:
    """Renders one scene from pybullet view / projection matrices into colour, depth and ids.

    Args:
        width: image width, pixels.
        height: image height, pixels.
    """

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = int(width), int(height)
        self._ctx = ctx = create_context()
        size = (self.width, self.height)
        with ctx:
            self._program = ctx.program(
                vertex_shader=_VERTEX_SHADER, fragment_shader=_FRAGMENT_SHADER
            )
            self._color = ctx.renderbuffer(size, components=4)
            self._depth = ctx.renderbuffer(size, components=1, dtype="f4")
            self._body = ctx.renderbuffer(size, components=1, dtype="i4")
            self._zbuffer = ctx.depth_renderbuffer(size)
            self._fbo = ctx.framebuffer([self._color, self._depth, self._body], self._zbuffer)
            # TinyRenderer samples each pixel at its corner, GL at its centre: shift by half a
            # pixel (1/W, 1/H in clip units; y is already flipped) so both draw the same pixels.
            self._program["pixel_offset"].value = (1.0 / self.width, -1.0 / self.height)
            # The flip of y in clip space mirrors the image, so outward faces wind clockwise.
            ctx.front_face = "cw"
        self._vao = None
        self._vbo = None
        self._textures = None
        self._flip = np.diag([1.0, -1.0, 1.0, 1.0]).astype(np.float32)

    def load(self, mesh: GLMesh, texture_layers: np.ndarray, lighting: Lighting) -> None:
        """Upload a scene.

        Args:
            mesh: the scene's triangles.
            texture_layers: (L, 64, 64, 3) uint8 texture images, row 0 at v = 0; layer 0 plain
                white.
            lighting: the scene's light (pybullet ``getCameraImage`` light arguments).
        """
        with self._ctx:  # current on this thread: a process may hold several renderers
            self._upload(mesh, texture_layers, lighting)

    def _upload(self, mesh: GLMesh, texture_layers: np.ndarray, lighting: Lighting) -> None:
        ctx = self._ctx
        self._release_scene()
        self._vbo = ctx.buffer(mesh.interleaved())
        self._vao = ctx.vertex_array(
            self._program,
            [
                (
                    self._vbo,
                    "3f 3f 2f 3f 1f 1i",
                    "in_position",
                    "in_normal",
                    "in_uv",
                    "in_color",
                    "in_layer",
                    "in_body",
                )
            ],
        )
        layers = np.ascontiguousarray(texture_layers, dtype=np.uint8)
        self._textures = ctx.texture_array(
            (TEXTURE_SIZE, TEXTURE_SIZE, len(layers)), 3, layers.tobytes()
        )
        import moderngl

        self._textures.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._textures.repeat_x = self._textures.repeat_y = True
        program = self._program
        direction = np.asarray(lighting.direction, dtype=np.float64)
        program["light_direction"].value = tuple(
            (direction / max(np.linalg.norm(direction), 1e-12)).tolist()
        )
        program["light_color"].value = tuple(float(c) for c in lighting.color)
        program["ambient"].value = float(lighting.ambient)
        program["diffuse_coefficient"].value = float(lighting.diffuse)
        program["specular_coefficient"].value = float(lighting.specular)
        program["textures"].value = 0

    def render(
        self, view: np.ndarray, projection: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Draw the scene once.

        Args:
            view: 16 floats, pybullet's column-major view matrix (world → eye, OpenGL eye frame).
            projection: 16 floats, pybullet's column-major projection matrix.

        Returns:
            ``(rgb, depth, body)``: (H, W, 3) uint8; (H, W) float32 eye-frame depth along the
            optical axis, metres (0 where nothing was drawn); (H, W) int32 look-up-table index
            (0 where nothing was drawn). Row 0 is the top of the image.
        """
        if self._vao is None:
            raise RuntimeError("load() a scene before rendering")
        with self._ctx:  # current on this thread: a process may hold several renderers
            return self._draw(view, projection)

    def _draw(
        self, view: np.ndarray, projection: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        projection_matrix = np.asarray(projection, dtype=np.float32).reshape(4, 4).T  # row-major
        flipped = self._flip @ projection_matrix
        self._program["view"].write(np.asarray(view, dtype=np.float32).tobytes())
        self._program["projection"].write(np.ascontiguousarray(flipped.T).tobytes())
        ctx = self._ctx
        self._fbo.use()
        self._fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self._textures.use(0)
        # Back faces culled, as TinyRenderer culls them (half the fragments of closed bodies).
        ctx.enable_only(ctx.DEPTH_TEST | ctx.CULL_FACE)
        self._vao.render()
        shape = (self.height, self.width)
        rgba = np.frombuffer(self._fbo.read(components=4, attachment=0), dtype=np.uint8).reshape(
            *shape, 4
        )
        depth = np.frombuffer(
            self._fbo.read(components=1, attachment=1, dtype="f4"), dtype=np.float32
        ).reshape(shape)
        body = np.frombuffer(
            self._fbo.read(components=1, attachment=2, dtype="i4"), dtype=np.int32
        ).reshape(shape)
        return rgba[:, :, :3].copy(), depth.copy(), body.copy()

    def _release_scene(self) -> None:
        for resource in (self._vao, self._vbo, self._textures):
            if resource is not None:
                resource.release()
        self._vao = self._vbo = self._textures = None

    def close(self) -> None:
        """Free every GL object and the context; safe to call twice."""
        ctx = getattr(self, "_ctx", None)
        if ctx is None:
            return
        with ctx:
            self._release_scene()
            for resource in (
                self._fbo,
                self._color,
                self._depth,
                self._body,
                self._zbuffer,
                self._program,
            ):
                resource.release()
        ctx.release()
        self._ctx = None


_PROBLEM: list[str | None] = []  # memo of gl_problem(): [] until asked


def gl_problem() -> str | None:
    """Why no OpenGL context can be made here (None: one can); checked once per process."""
    if not _PROBLEM:
        try:
            create_context().release()
            _PROBLEM.append(None)
        except GLUnavailableError as error:
            _PROBLEM.append(str(error))
    return _PROBLEM[0]


def resolve_renderer(name: str) -> str:
    """The renderer that ``name`` means here: ``"auto"`` is ``"gl"`` where an OpenGL context can
    be made and ``"tiny"`` otherwise (with one warning per process); other names are themselves."""
    if name != "auto":
        return name
    problem = gl_problem()
    if problem is None:
        return "gl"
    if not _WARNED:
        _WARNED.append(True)
        warnings.warn(
            f"renderer='auto' falls back to pybullet's TinyRenderer (about 4x slower per frame): {problem}",
            RuntimeWarning,
            stacklevel=2,
        )
    return "tiny"


_WARNED: list[bool] = []
