"""objnav_env: object-goal navigation in procedurally generated apartments (PyBullet, CPU).

Importing the package registers the env IDs in :data:`ENV_IDS` with Gymnasium, so
``gymnasium.make("objnav_env:ObjNav-v0")`` works in any process.
"""

from __future__ import annotations

import gymnasium

from objnav_env.scene.spec import SceneError

__version__ = "0.2.0"

#: Registered env IDs and the keyword arguments they fix.
ENV_SPECS: dict[str, dict[str, object]] = {
    # CPU default: 160x120 camera (SemExp's downsampled resolution), 5 cm map cells.
    "ObjNav-v0": {},
    # Habitat's discrete actions (forward 0.25 m, turn 30 degrees).
    "ObjNavDiscrete-v0": {"action_type": "discrete"},
    # The paper's fidelity: 640x480 camera, 3 cm map cells.
    "ObjNavHD-v0": {"width": 640, "height": 480, "cell_size": 0.03},
}
ENV_IDS: tuple[str, ...] = tuple(ENV_SPECS)

#: The registered horizon (``env.spec.max_episode_steps``), the default ``task.max_steps``.
MAX_EPISODE_STEPS = 1000


def _register() -> None:
    for env_id, kwargs in ENV_SPECS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="objnav_env.envs:ObjNavEnv",
            kwargs=dict(kwargs),
            # The env truncates itself at task.max_steps (default the same), with the metrics.
            max_episode_steps=MAX_EPISODE_STEPS,
        )


def load_scene(path):  # noqa: ANN001, ANN201 - re-exported with its own docstring
    """Load a scene file (see :func:`objnav_env.scene.io.scenes.load_scene`)."""
    from objnav_env.scene.io.scenes import load_scene as _load

    return _load(path)


_register()

__all__ = ["ENV_IDS", "ENV_SPECS", "SceneError", "load_scene", "__version__"]
