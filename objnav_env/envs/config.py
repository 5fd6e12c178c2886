"""The env's configuration: one frozen dataclass, validated, built from keyword arguments."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from numbers import Integral
from typing import Any

from objnav_env.core.docstrings import attribute_docs, markdown_roles
from objnav_env.core.validation import (
    UnknownOptionError,
    check_choice,
    check_flag,
    check_int,
    check_number,
    did_you_mean,
    unknown_option,
)
from objnav_env.envs.observations import OBSERVATIONS
from objnav_env.mapping.egomaps import EgoMapConfig
from objnav_env.mapping.methods.configs import MethodConfig
from objnav_env.mapping.methods.tuning import TUNINGS
from objnav_env.mapping.projection import ProjectionConfig
from objnav_env.perception import PERCEPTIONS
from objnav_env.scene.dataset.library import SPLITS
from objnav_env.sim.camera import RENDERER_NAMES, CameraConfig
from objnav_env.task.objectnav import TaskConfig
from objnav_env.task.robot import ACTION_TYPES, FOUND_DECISIONS, RobotConfig

#: Settings given as component dataclasses (or as dicts of their fields).
NESTED: dict[str, type] = {
    "camera": CameraConfig,
    "robot": RobotConfig,
    "task": TaskConfig,
    "ego_maps": EgoMapConfig,
    "projection": ProjectionConfig,
}


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an :class:`~objnav_env.envs.ObjNavEnv`.

    Attributes:
        split: episode split, one of "train", "val", "test".
        perception: perception model name (see ``objnav_env.perception.PERCEPTIONS``).
        method: aggregation method name (see ``objnav_env.mapping.methods.METHODS``).
        action_type: "continuous" (paper) or "discrete" (Habitat).
        found_decision: who raises the found decision: "rule" (the method's found rule,
            the paper's default) or "policy" (an extra found action, see
            :class:`~objnav_env.task.robot.FoundAction`; the rule's verdict is then only
            reported, as ``info["found_rule"]``).
        width: camera width, pixels.
        height: camera height, pixels.
        cell_size: semantic map cell size, metres.
        nav_cell_size: navigation / collision grid cell size, metres.
        renderer: "auto" (default: "gl" where an OpenGL context can be made, else "tiny" with a
            warning), "gl" (one OpenGL pass, ``objnav_env.sim.gl_renderer``; the same frames as
            "tiny" at a quarter of the cost or less), "tiny" (pybullet's CPU TinyRenderer, the
            reference) or "egl" (pybullet's eglRenderer plugin).
        torch_threads: torch intra-op threads of a learned perception model's forward pass
            (default 1, one per env worker, so that vector envs and Ray workers never
            oversubscribe the cores; the process's own torch setting is restored after each
            pass). Ignored by models without a network.
        culling: skip bodies the camera provably cannot see when rendering (identical
            frames, cheaper in large apartments; see ``objnav_env.sim.culling``).
        calibrated: use the perception model's fitted temperature (False: T = 1).
        uncertainty_found: the method's uncertainty found rule on or off (None: the
            method's default; only methods that have one accept a value).
        perception_params: options of the perception model (the fields of its ``params_type``;
            ``noisy``: :class:`~objnav_env.perception.noisy.NoiseConfig`, e.g.
            ``{"confusion": 0.3}``); None for its defaults.
        method_params: parameter overrides for the method (default: the values
            tuned for this perception model, see ``objnav_env.pipelines.tune_methods``).
        tuning: which tuned parameters: "shortest_path" (the paper's, tuned with the
            expert), "search" (tuned with the uncertainty-aware frontier explorer) or "agent"
            (tuned with the PPO agent ``ppo_scratch``); methods a profile has no values for
            use their shortest-path values.
        scene_repeat: drawn episodes (resets without an episode option) stay in one apartment
            for this many resets in a row, drawn uniformly among its episodes; 1 (default)
            draws every episode from the whole split. Loading an apartment costs about 0.5 s
            against 0.07 s for a reset in the loaded one, so training sets 4 or more.
        observation: observation type, "camera" (Habitat sensors), "camera_uint8_depth" (the
            same with depth as a uint8 image SB3 feeds to a CNN) or "ego_maps" (map crops for
            learned policies); see ``objnav_env.envs.observations``.
        ego_maps: crop settings of the "ego_maps" observation.
        projection: which points enter the map (the height cut; see
            :class:`~objnav_env.mapping.projection.ProjectionConfig`).
        dataset_dir: dataset folder; None for the shipped ``scenes/``.
        camera, robot, task: component settings (resolution fields above override the camera's).
    """

    split: str = "train"
    perception: str = "gt"
    method: str = "ground_truth"
    action_type: str = "continuous"
    found_decision: str = "rule"
    width: int = 160
    height: int = 120
    cell_size: float = 0.05
    nav_cell_size: float = 0.05
    renderer: str = "auto"
    culling: bool = True
    torch_threads: int = 1
    calibrated: bool = True
    uncertainty_found: bool | None = None
    perception_params: Mapping[str, Any] | None = None
    method_params: Mapping[str, Any] | None = None
    tuning: str = "shortest_path"
    scene_repeat: int = 1
    observation: str = "camera"
    ego_maps: EgoMapConfig = field(default_factory=EgoMapConfig)
    projection: ProjectionConfig = field(default_factory=ProjectionConfig)
    dataset_dir: str | None = None
    camera: CameraConfig = field(default_factory=CameraConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    task: TaskConfig = field(default_factory=TaskConfig)

    def __post_init__(self) -> None:
        check_choice("split", self.split, SPLITS)
        check_choice("renderer", self.renderer, RENDERER_NAMES)
        check_choice("tuning", self.tuning, TUNINGS)
        check_choice("found_decision", self.found_decision, FOUND_DECISIONS)
        PERCEPTIONS.get(self.perception)
        if self.perception_params is not None and not isinstance(self.perception_params, Mapping):
            raise ValueError(
                f"perception_params must be a dict of option values, got {self.perception_params!r}"
            )
        if self.method_params is not None and not isinstance(self.method_params, Mapping):
            raise ValueError(
                f"method_params must be a dict of parameter values, got {self.method_params!r}"
            )
        self.method_config  # noqa: B018  (validates the method switches)
        ACTION_TYPES.get(self.action_type)
        OBSERVATIONS.get(self.observation)
        for name in ("calibrated", "culling"):
            check_flag(name, getattr(self, name))
        for name in ("width", "height"):
            if isinstance(getattr(self, name), bool) or not isinstance(
                getattr(self, name), Integral
            ):
                raise ValueError(
                    f"{name} must be an integer number of pixels, got {getattr(self, name)!r}"
                )
        check_int("scene_repeat", self.scene_repeat, 1, 10_000)
        check_int("torch_threads", self.torch_threads, 1, 256)
        check_number("cell_size", self.cell_size, 0.005, 0.5, "m")
        check_number("nav_cell_size", self.nav_cell_size, 0.01, 0.2, "m")
        for name, kind in NESTED.items():
            if not isinstance(getattr(self, name), kind):
                raise ValueError(
                    f"{name} must be a {kind.__name__} or a dict of its fields, got {getattr(self, name)!r}"
                )
        # Validates the resolution through CameraConfig's own checks.
        object.__setattr__(self, "camera", self.camera_config)

    @property
    def method_config(self) -> MethodConfig:
        """The method with its switches as a :class:`~objnav_env.mapping.methods.configs.MethodConfig`."""
        weighting = dict(self.method_params or {}).get("weighting")
        return MethodConfig(self.method, self.calibrated, self.uncertainty_found, weighting)

    @property
    def camera_config(self) -> CameraConfig:
        return replace(self.camera, width=int(self.width), height=int(self.height))

    @classmethod
    def from_kwargs(cls, **kwargs: object) -> EnvConfig:
        """Build from ``gymnasium.make`` keyword arguments; unknown keys are rejected
        with a suggestion. Nested settings may be given as dicts (``task={"max_steps": 500}``)."""
        known = {f.name: f for f in fields(cls)}
        nested = NESTED
        values = {}
        for key, value in kwargs.items():
            if key not in known:
                raise unknown_option("ObjNavEnv.__init__", key, known)
            if key in nested and isinstance(value, dict):
                value = _nested(nested[key], key, value)
            values[key] = value
        return cls(**values)  # type: ignore[arg-type]


def horizon_option(task: dict[str, Any] | Any) -> dict[str, Any]:
    """``gymnasium.make``'s ``max_episode_steps`` for a ``task`` setting with its own
    ``max_steps`` (so a limit above the registered 1000 steps is not cut by ``TimeLimit``)."""
    max_steps = (
        task.get("max_steps") if isinstance(task, dict) else getattr(task, "max_steps", None)
    )
    return {"max_episode_steps": max_steps} if max_steps is not None else {}


def _nested(kind: type, name: str, values: dict) -> object:
    allowed = {f.name for f in fields(kind)}
    for key in values:
        if key not in allowed:
            raise UnknownOptionError(
                f"unknown {name} option {key!r}{did_you_mean(key, allowed)}; known: {', '.join(sorted(allowed))}"
            )
    return kind(**values)


def option_descriptions() -> dict[str, str]:
    """Each :class:`EnvConfig` field → its description, read from the class docstring's
    ``Attributes`` section (one line per field, Sphinx roles reduced to their names)."""
    return {name: markdown_roles(text) for name, text in attribute_docs(EnvConfig).items()}


def options_markdown() -> str:
    """The docs' option table (docs/env.md): every :class:`EnvConfig` field, its default and
    its description, in field order; a test checks the page shows the current one."""
    described = option_descriptions()
    defaults = EnvConfig()
    lines = ["| option | default | meaning |", "|---|---|---|"]
    for option in fields(EnvConfig):
        value = getattr(defaults, option.name)
        if option.name in NESTED:
            inner = ", ".join(f.name for f in fields(NESTED[option.name]))
            default = f"`{NESTED[option.name].__name__}()`: {inner}"
        else:
            default = f"`{value!r}`"
        lines.append(f"| `{option.name}` | {default} | {described[option.name]} |")
    return "\n".join(lines)
