"""The one-pass GL renderer against TinyRenderer (the reference), and its fallback and errors.

Parity is measured on random navigable poses of several shipped apartments at every
registered ID's camera: instance ids on >= 99 % of the pixels off a 1-pixel band at label
edges, depth's median absolute difference <= 1 cm, and the RGB difference reported (printed
with ``-s``) and bounded.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import ndimage

import objnav_env
from helpers import two_room_parts, two_room_scene
from objnav_env.envs.config import EnvConfig
from objnav_env.scene.dataset.library import SceneLibrary
from objnav_env.sim import gl_renderer
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.gl_renderer import GLUnavailableError, gl_problem, resolve_renderer
from objnav_env.sim.simulator import Simulator

pytestmark = pytest.mark.skipif(
    gl_problem() is not None, reason=f"no OpenGL context: {gl_problem()}"
)

SCENES = ("val_000", "val_004", "val_007", "val_012", "val_014")


def _resolution(env_id: str) -> tuple[int, int]:
    config = EnvConfig.from_kwargs(**objnav_env.ENV_SPECS[env_id])
    return config.width, config.height


def _poses(assets, count: int, rng: np.random.Generator) -> list[tuple[float, float, float]]:
    cells = np.argwhere(assets.grid.navigable)
    picked = cells[rng.integers(len(cells), size=count)]
    xy = np.asarray(assets.grid.cell_to_world(picked)).reshape(-1, 2)
    return [(float(x), float(y), float(rng.uniform(-np.pi, np.pi))) for x, y in xy]


def _away_from_edges(frame) -> np.ndarray:
    """Pixels whose 3x3 neighbourhood holds one label (the 1-pixel band at edges left out)."""
    label = frame.semantic.astype(np.int64) * 100_000 + frame.instance
    return ndimage.maximum_filter(label, 3) == ndimage.minimum_filter(label, 3)


def parity(width: int, height: int, poses_per_scene: int, seed: int = 0) -> dict[str, float]:
    """Render the same poses with both renderers; the agreement figures over all of them."""
    library = SceneLibrary()
    rng = np.random.default_rng(seed)
    camera = CameraConfig(width=width, height=height)
    sims = {name: Simulator(camera, renderer=name) for name in ("tiny", "gl")}
    ids, depth_errors, rgb_errors, frames = [], [], [], 0
    try:
        for scene in SCENES:
            assets = library.get("val", scene)
            for sim in sims.values():
                sim.load(assets.parts, assets.scene.lighting)
            for pose in _poses(assets, poses_per_scene, rng):
                tiny, gl = sims["tiny"].render(*pose), sims["gl"].render(*pose)
                inner = _away_from_edges(tiny)
                ids.append(
                    (tiny.instance == gl.instance)[inner] & (tiny.semantic == gl.semantic)[inner]
                )
                both = (tiny.depth > 0) & (gl.depth > 0)
                depth_errors.append(np.abs(tiny.depth - gl.depth)[both])
                rgb_errors.append(
                    np.abs(tiny.rgb.astype(np.int16) - gl.rgb.astype(np.int16)).ravel()
                )
                frames += 1
    finally:
        for sim in sims.values():
            sim.close()
    rgb = np.concatenate(rgb_errors)
    return {
        "frames": frames,
        "id_agreement": float(np.concatenate(ids).mean()),
        "depth_median_abs_m": float(np.median(np.concatenate(depth_errors))),
        "rgb_mean_abs": float(rgb.mean()),
        "rgb_exact_share": float((rgb == 0).mean()),
        "rgb_within_2_share": float((rgb <= 2).mean()),
    }


def _check(figures: dict[str, float]) -> None:
    print(figures)
    assert figures["id_agreement"] >= 0.99
    assert figures["depth_median_abs_m"] <= 0.01
    # TinyRenderer's shading is reproduced up to its float rounding: colours differ by a
    # level or two, except where a texel boundary falls between the two samplers.
    assert figures["rgb_within_2_share"] >= 0.95 and figures["rgb_mean_abs"] <= 3.0


def test_parity_with_tiny_renderer_on_200_poses_at_the_default_camera():
    figures = parity(*_resolution("ObjNav-v0"), poses_per_scene=40)
    assert figures["frames"] == 200
    _check(figures)


@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_parity_at_every_ids_camera(env_id):
    width, height = _resolution(env_id)
    # TinyRenderer takes ~150 ms per 640x480 frame: fewer poses there in the default run.
    _check(parity(width, height, poses_per_scene=4 if width * height > 160 * 120 else 20, seed=1))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", objnav_env.ENV_IDS)
def test_parity_at_every_ids_camera_on_200_poses(env_id):
    _check(parity(*_resolution(env_id), poses_per_scene=40, seed=2))


def test_gl_frames_are_deterministic_and_scene_switches_leave_nothing_behind():
    library = SceneLibrary()
    first, second = library.get("val", "val_000"), library.get("val", "val_001")
    switched = Simulator(CameraConfig(width=48, height=36), renderer="gl")
    fresh = Simulator(CameraConfig(width=48, height=36), renderer="gl")
    switched.load(first.parts, first.scene.lighting)
    switched.load(second.parts, second.scene.lighting)
    fresh.load(second.parts, second.scene.lighting)
    x, y = second.grid.origin[0] + 2.0, second.grid.origin[1] + 2.0
    for yaw in (0.0, 1.5, 3.0):
        a, b = switched.render(x, y, yaw), fresh.render(x, y, yaw)
        assert (
            np.array_equal(a.rgb, b.rgb)
            and np.array_equal(a.depth, b.depth)
            and np.array_equal(a.instance, b.instance)
        )
    switched.close()
    fresh.close()
    fresh.close()  # idempotent


def test_gl_simulator_still_answers_ray_and_contact_queries():
    sim = Simulator(CameraConfig(width=80, height=60), renderer="gl")
    sim.load(two_room_parts(), two_room_scene().lighting)
    hits = sim.first_hit_instances(
        np.array([[1.0, 2.0, 0.88]] * 2), np.array([[3.0, 2.0, 0.3], [1.0, 0.5, 0.3]])
    )
    assert hits.tolist() == [1, 0]
    assert sim.robot_contacts(3.0, 2.0, 0.18, 0.9) and not sim.robot_contacts(1.0, 1.0, 0.18, 0.9)
    frame = sim.render(1.0, 2.0, 0.0)
    assert (
        frame.rgb.dtype == np.uint8
        and frame.depth.dtype == np.float32
        and frame.instance.dtype == np.int32
    )
    assert set(np.unique(frame.instance).tolist()) == {0, 1}
    sim.close()
    with pytest.raises(RuntimeError, match="closed"):
        sim.render(0, 0, 0)


def test_auto_resolves_to_gl_and_info_says_so():
    import gymnasium as gym

    assert resolve_renderer("auto") == "gl" and resolve_renderer("tiny") == "tiny"
    env = gym.make("objnav_env:ObjNav-v0", split="val")
    _, info = env.reset(seed=0)
    assert env.unwrapped.renderer == "gl" and info["renderer"] == "gl"
    assert env.step(env.action_space.sample())[4]["renderer"] == "gl"
    env.close()


def test_without_a_context_auto_falls_back_to_tiny_with_one_warning(monkeypatch):
    monkeypatch.setattr(gl_renderer, "_PROBLEM", ["no libEGL here"])
    monkeypatch.setattr(gl_renderer, "_WARNED", [])
    with pytest.warns(RuntimeWarning, match="TinyRenderer.*no libEGL here"):
        assert resolve_renderer("auto") == "tiny"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert resolve_renderer("auto") == "tiny"  # once per process


def test_asking_for_gl_without_egl_names_what_to_install(monkeypatch):
    import moderngl

    def no_egl(**kwargs):
        raise Exception("libEGL.so: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_context", no_egl)
    with pytest.raises(GLUnavailableError, match="libegl1 libegl-mesa0 libgl1-mesa-dri.*libEGL.so"):
        Simulator(CameraConfig(width=16, height=16), renderer="gl")


def test_several_renderers_in_one_process_each_draw_their_own_scene():
    library = SceneLibrary()
    scenes = [library.get("val", "val_000"), library.get("val", "val_003")]
    camera = CameraConfig(width=48, height=36)
    alone = []
    for assets in scenes:
        sim = Simulator(camera, renderer="gl")
        sim.load(assets.parts, assets.scene.lighting)
        alone.append(sim.render(assets.grid.origin[0] + 2.0, assets.grid.origin[1] + 2.0, 0.5))
        sim.close()
    sims = [Simulator(camera, renderer="gl") for _ in scenes]
    for sim, assets in zip(sims, scenes):
        sim.load(assets.parts, assets.scene.lighting)
    for _ in range(2):  # interleaved: each must make its own context current
        for sim, assets, frame in zip(sims, scenes, alone):
            again = sim.render(assets.grid.origin[0] + 2.0, assets.grid.origin[1] + 2.0, 0.5)
            assert np.array_equal(again.rgb, frame.rgb) and np.array_equal(
                again.instance, frame.instance
            )
    for sim in sims:
        sim.close()


def test_a_forked_child_renders_after_its_parent_did():
    # Mesa's llvmpipe helper threads do not survive fork: the renderer keeps rasterising in the
    # calling thread unless LP_NUM_THREADS says otherwise (AsyncVectorEnv forks on Linux).
    import multiprocessing

    assets = SceneLibrary().get("val", "val_000")
    camera = CameraConfig(width=48, height=36)
    pose = (assets.grid.origin[0] + 2.0, assets.grid.origin[1] + 2.0, 0.0)
    sim = Simulator(camera, renderer="gl")
    sim.load(assets.parts, assets.scene.lighting)
    expected = sim.render(*pose).instance
    context = multiprocessing.get_context("fork")
    queue = context.Queue()

    def child() -> None:
        other = Simulator(camera, renderer="gl")
        other.load(assets.parts, assets.scene.lighting)
        queue.put(other.render(*pose).instance)

    process = context.Process(target=child)
    process.start()
    process.join(60)
    alive = process.is_alive()
    process.kill()
    assert not alive, "the forked child hung on its first frame"
    assert np.array_equal(queue.get(timeout=5), expected)
    sim.close()


def test_back_faces_are_culled_as_tinyrenderer_culls_them():
    import trimesh

    from objnav_env.scene.meshes import Part
    from objnav_env.scene.spec import Appearance

    # A lone quad (an open mesh) in front of the camera, facing it and facing away.
    corners = [[2.5, 1.5, 0.2], [2.5, 2.5, 0.2], [2.5, 2.5, 1.2], [2.5, 1.5, 1.2]]
    for facing_away in (False, True):
        quad = trimesh.Trimesh(vertices=corners, faces=[[0, 1, 2], [0, 2, 3]], process=False)
        if (
            np.asarray(quad.face_normals)[0, 0] > 0
        ) != facing_away:  # the camera at x = 1 looks along +x
            quad.invert()
        parts = [
            *two_room_parts(with_box=False),
            Part(quad, "sofa", 7, Appearance((0.8, 0.2, 0.2))),
        ]
        frames = {}
        for renderer in ("tiny", "gl"):
            sim = Simulator(CameraConfig(width=80, height=60), renderer=renderer)
            sim.load(parts, two_room_scene().lighting)
            frames[renderer] = sim.render(1.0, 2.0, 0.0)
            sim.close()
        seen = (frames["tiny"].instance == 7).sum()
        assert (seen == 0) if facing_away else (seen > 1000)
        assert np.array_equal(frames["gl"].instance, frames["tiny"].instance)
