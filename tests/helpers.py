"""Small handmade scenes for unit tests (no generator involved)."""

from __future__ import annotations

import os
import signal
import subprocess
import time

from objnav_env.scene.geometry import Mesh
from objnav_env.scene.meshes import Part, structure_parts
from objnav_env.scene.spec import Appearance, Room, Scene, Wall


def appearance(color=(0.7, 0.7, 0.7), texture="plain") -> Appearance:
    return Appearance(color, texture, 1, 0.5)


def two_room_scene() -> Scene:
    """Two rooms (5x4 m and 2.9x4 m) joined by a 1 m doorway at x = 5.05, y in [1.5, 2.5]."""
    rooms = (
        Room("living_room", (0.0, 0.0, 5.0, 4.0), appearance((0.6, 0.5, 0.4), "wood")),
        Room("bedroom", (5.1, 0.0, 8.0, 4.0), appearance((0.5, 0.5, 0.6), "tiles")),
    )
    wall = appearance((0.9, 0.9, 0.85), "noise")
    walls = (
        Wall((-0.05, -0.05), (8.05, -0.05), 0.1, 2.5, wall),
        Wall((-0.05, 4.05), (8.05, 4.05), 0.1, 2.5, wall),
        Wall((-0.05, -0.05), (-0.05, 4.05), 0.1, 2.5, wall),
        Wall((8.05, -0.05), (8.05, 4.05), 0.1, 2.5, wall),
        Wall((5.05, 0.0), (5.05, 1.5), 0.1, 2.5, wall),
        Wall((5.05, 2.5), (5.05, 4.0), 0.1, 2.5, wall),
    )
    return Scene("two_rooms", 0, 2.5, rooms, walls, (), ())


def box_part(size, centre_xy, category="sofa", instance_id=1, z0=0.0) -> Part:
    mesh = Mesh.box(size).translated((centre_xy[0], centre_xy[1], z0 + size[2] / 2))
    return Part(mesh, category, instance_id, appearance((0.2, 0.6, 0.3), "checker"))


def two_room_parts(with_box: bool = True) -> list[Part]:
    parts = structure_parts(two_room_scene())
    if with_box:
        parts.append(box_part((0.8, 0.5, 0.7), (3.0, 2.0)))
    return parts


# --------------------------------------------------------------------------- document mutations
# For tests that break a decoded JSON document in one place. A path is dotted ("objects.0.size",
# digits index arrays) or a tuple of keys.
def _keys(path: str | tuple) -> tuple:
    if isinstance(path, tuple):
        return path
    return tuple(int(k) if k.lstrip("-").isdigit() else k for k in path.split("."))


def _parent(doc: dict, keys: tuple):
    for key in keys[:-1]:
        doc = doc[key]
    return doc


def set_at(path: str | tuple, value):
    """A mutation setting the member at ``path`` to ``value``."""
    keys = _keys(path)

    def mutate(doc: dict) -> None:
        _parent(doc, keys)[keys[-1]] = value

    return mutate


def delete_at(path: str | tuple):
    """A mutation deleting the member at ``path``."""
    keys = _keys(path)

    def mutate(doc: dict) -> None:
        del _parent(doc, keys)[keys[-1]]

    return mutate


def rename_at(path: str | tuple, new: str):
    """A mutation renaming the member at ``path`` to ``new`` (same object)."""
    keys = _keys(path)

    def mutate(doc: dict) -> None:
        parent = _parent(doc, keys)
        parent[new] = parent.pop(keys[-1])

    return mutate


#: A PPO run small enough for the default suite (train.py settings).
TINY_PPO = {
    "n_envs": 1,
    "total_steps": 128,
    "n_steps": 64,
    "batch_size": 32,
    "n_epochs": 1,
    "checkpoint_every": 64,
    "eval_every": 128,
    "eval_episodes": 1,
    "env_options": {
        "perception": "gt",
        "ego_maps": {"pixels": 16},
        "task": {"max_steps": 20},
        "width": 64,
        "height": 48,
    },
}


#: The from-scratch recipe in miniature: ego maps with the 12-bin direction input, its
#: auxiliary head and a curriculum that moves after every episode.
DIRECTION_OPTIONS = {
    "perception": "gt",
    "ego_maps": {"pixels": 16, "direction_bins": 12},
    "task": {"max_steps": 40},
    "width": 64,
    "height": 48,
    "scene_repeat": 4,
}
TINY_DIRECTION = {
    **TINY_PPO,
    "env_options": DIRECTION_OPTIONS,
    "aux_coef": 0.1,
    "direction_curriculum": {"min_episodes": 1, "min_episodes_between": 1, "success_rate": 0.0},
}


def render_tiny_frames(folder):
    """A tiny labelled frame set (one val trajectory plus 12 random poses at 64×48) saved as
    ``train``, ``calib`` and ``test`` in ``folder``; returns the frames."""
    from objnav_env.pipelines.render_frames import render_set

    frames = render_set(
        "val", None, trajectory_episodes=1, random_frames=12, seed=0, resolution=(64, 48)
    )
    for name in ("train", "calib", "test"):
        frames.save(folder / f"{name}.npz")
    return frames


def start_stoppable(command: list[str], cwd) -> subprocess.Popen:
    """Start ``command`` with stderr piped and SIGINT at its default: a shell that starts a job
    in the background (as CI may run the tests) makes it ignore SIGINT, and children inherit
    that; a terminal's Ctrl-C reaches a foreground run."""
    return subprocess.Popen(
        command,
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def stop_when_ready(process, ready, stop, timeout: float) -> str:
    """Send ``stop`` once ``ready()`` holds (within ``timeout`` s), check the exit status is the
    shell's 128 + signal and that no traceback was printed, and return the one line it printed."""
    deadline = time.time() + timeout
    while not ready() and time.time() < deadline:
        assert process.poll() is None, process.stderr.read()[-2000:]
        time.sleep(0.05)
    os.kill(process.pid, stop)
    assert process.wait(timeout=60) == 128 + stop
    error = process.stderr.read()
    assert "Traceback" not in error, error
    (line,) = [text for text in error.splitlines() if text.strip()]
    return line
