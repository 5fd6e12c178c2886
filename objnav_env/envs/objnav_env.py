"""The ObjectNav Gymnasium environment."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import ClosedEnvironmentError
from gymnasium.utils import EzPickle

from objnav_env.core.categories import category_index
from objnav_env.core.frame import Frame
from objnav_env.core.metrics import TEXT_KEYS
from objnav_env.envs import rendering
from objnav_env.envs.config import EnvConfig
from objnav_env.envs.info import numpy_typed
from objnav_env.envs.observations import OBSERVATIONS
from objnav_env.mapping.detections import DetectionCounter, footprint_box
from objnav_env.mapping.egomaps import EgoMapConfig
from objnav_env.mapping.frontier_planner import PlannerView
from objnav_env.mapping.geometry import GeometryMap
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import MethodMap
from objnav_env.mapping.methods.configs import label_only_methods
from objnav_env.mapping.pipeline import MapPipeline, Perceived, TrackedMethod
from objnav_env.mapping.projection import CellObservation, ProjectionConfig
from objnav_env.perception import Perception, PerceptionOutput
from objnav_env.perception.base import build_perception
from objnav_env.scene.dataset.episodes import Episode
from objnav_env.scene.dataset.fields import goal_distance_field
from objnav_env.scene.dataset.library import (
    SceneAssets,
    SceneLibrary,
    load_split,
    split_dir,
)
from objnav_env.scene.dataset.verify import check_episode
from objnav_env.scene.navigation.navgrid import NavGridConfig
from objnav_env.sim.camera import CameraConfig
from objnav_env.sim.gl_renderer import resolve_renderer
from objnav_env.sim.simulator import Simulator
from objnav_env.task.objectnav import ObjectNavTask, TaskConfig
from objnav_env.task.robot import ACTION_TYPES, FoundAction, Motion, Pose2D, RobotConfig, integrate

_FIELD_CACHE = 16
#: Frames (and deterministic perception outputs) kept per scene for exactly repeated poses:
#: a full turn in place in 30-degree steps revisits 12 poses.
_POSE_MEMO = 12


class EnvClosedError(ClosedEnvironmentError, RuntimeError):
    """``step()`` or ``render()`` on an :class:`ObjNavEnv` after ``close()`` (until a ``reset()``).

    Both a Gymnasium :class:`~gymnasium.error.ClosedEnvironmentError` (what its vector envs
    raise when used after ``close()``) and a ``RuntimeError`` (what the env raises for a step
    without a running episode), so handlers of either catch it.
    """


#: The nested settings' defaults (frozen, so one instance serves every env's signature).
_DEFAULTS = EnvConfig()


class ObjNavEnv(gym.Env, EzPickle):
    """Object-goal navigation in procedurally generated apartments.

    ## Description

    A cylinder robot with an RGB-D camera starts in an unexplored apartment and must
    find an instance of a target category (chair, bed, plant, toilet, tv_monitor, sofa).
    Each step the camera frame is passed through a perception model and fused into a
    bird's-eye-view semantic map by an aggregation method; the method's *found
    decision* (agent within the found radius of a mapped target) ends the episode. It
    succeeds if the agent is then within 1 m of a target instance that is visible from
    there (Habitat 2023 ObjectNav rules).

    ## Action Space

    ``action_type="continuous"`` (default, the paper's): ``Box(-1, 1, (2,), float32)``;
    ``a[0]`` maps to a linear speed in [0, 0.25] m/s (-1 → stand still), ``a[1]`` to an
    angular speed in [-30, 30] °/s (positive = left); one step lasts 1 s. Values outside
    [-1, 1] are clipped; NaN/inf raise ``ValueError`` and leave the state unchanged.
    ``action_type="discrete"``: ``Discrete(3)``: 0 forward 0.25 m, 1 turn left 30°,
    2 turn right 30°. A move that would hit an obstacle stops just before it.
    ``found_decision="policy"`` adds a found action (a third dimension, ``> 0`` raises it;
    discrete ``3``): the policy, not the method's rule, raises the found decision, and
    ``info["found_rule"]`` reports what the rule would have said.

    ## Observation Space

    Chosen by ``observation`` (see :mod:`objnav_env.envs.observations`). ``"ego_maps"``:
    ``local`` and ``global`` ego-centric map crops ``Box(0, 255, (C, n, n), uint8)`` and a
    ``task`` vector (goal one-hot, last motion, collision flag). ``"camera"`` (default), a ``Dict``:

    - ``rgb``: ``Box(0, 255, (H, W, 3), uint8)`` camera image.
    - ``depth``: ``Box(0, 5, (H, W, 1), float32)`` metric depth in metres; 0 = invalid
      (closer than 0.5 m, farther than 5 m, or nothing hit).
    - ``gps``: ``Box(-100, 100, (2,), float32)`` position in the start pose's frame,
      (forward, left) in metres.
    - ``compass``: ``Box(-pi, pi, (1,), float32)`` heading relative to the start, radians.
    - ``objectgoal``: ``Discrete(6)`` index into ``TARGET_CATEGORIES``.

    ``"camera_uint8_depth"``: the same, with ``depth`` as ``Box(0, 255, (H, W, 1), uint8)``:
    channel-last, code = round(metres × 255 / ``camera.max_depth``) (5 m by default), 0 =
    invalid; an image SB3's ``MultiInputPolicy`` feeds to a CNN
    (:class:`~objnav_env.envs.observations.CameraUint8DepthObservation`).

    ## Rewards

    The released code's shaping: +1 per metre of decrease of the geodesic distance to
    the nearest view point, -0.1 per collision, +10 for a correct found decision,
    -0.0025 per step; ``task={"reward_false_found": r}`` adds r for a false found decision
    (0 by default). The terms are in ``info["reward_terms"]``.

    ## Starting State

    An episode of the split (random with the env's RNG, or chosen with
    ``reset(options={"episode_index": i})`` / ``{"episode_id": "..."}``).

    ## Episode End

    ``terminated`` when the found decision is raised (right or wrong); ``truncated``
    after ``task.max_steps`` steps (1000, the IDs' registered ``max_episode_steps``: Gymnasium's
    ``TimeLimit`` truncates at the same step; give both when raising it). Every ``info``
    holds the episode's metrics so far, so the last step's are the episode's whoever
    truncates it: the keys of :data:`~objnav_env.core.metrics.METRICS` (``success``, ``spl``,
    the detection counts #FP and #FN, ...) and ``is_success`` (SB3's key); numbers are numpy
    scalars, ``pose`` a float32 array (:mod:`objnav_env.envs.info`).

    ## Arguments

    ``gymnasium.make("objnav_env:ObjNav-v0", split="val", perception="gt",
    method="ground_truth", action_type="continuous", width=160, height=120,
    cell_size=0.05, renderer="auto", render_mode="rgb_array")``; see
    :class:`~objnav_env.envs.config.EnvConfig` for all options.

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        split: str = "train",
        perception: str = "gt",
        method: str = "ground_truth",
        action_type: str = "continuous",
        found_decision: str = "rule",
        width: int = 160,
        height: int = 120,
        cell_size: float = 0.05,
        nav_cell_size: float = 0.05,
        renderer: str = "auto",
        culling: bool = True,
        torch_threads: int = 1,
        calibrated: bool = True,
        uncertainty_found: bool | None = None,
        perception_params: Mapping[str, Any] | None = None,
        method_params: Mapping[str, Any] | None = None,
        tuning: str = "shortest_path",
        scene_repeat: int = 1,
        observation: str = "camera",
        ego_maps: EgoMapConfig | Mapping[str, Any] = _DEFAULTS.ego_maps,
        projection: ProjectionConfig | Mapping[str, Any] = _DEFAULTS.projection,
        dataset_dir: str | None = None,
        camera: CameraConfig | Mapping[str, Any] = _DEFAULTS.camera,
        robot: RobotConfig | Mapping[str, Any] = _DEFAULTS.robot,
        task: TaskConfig | Mapping[str, Any] = _DEFAULTS.task,
        **unknown: Any,
    ) -> None:
        # The options are EnvConfig's fields, with its defaults (a test keeps the two equal);
        # ``unknown`` only collects misspelt names, which EnvConfig refuses with a suggestion.
        given = locals()
        kwargs = {f.name: given[f.name] for f in fields(EnvConfig)} | unknown
        EzPickle.__init__(self, render_mode=render_mode, **kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; known: {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.config = config = EnvConfig.from_kwargs(**kwargs)
        #: The renderer drawing the frames: ``config.renderer`` with ``"auto"`` resolved
        #: (``"gl"`` where an OpenGL context can be made, else ``"tiny"``); also ``info["renderer"]``.
        self.renderer = resolve_renderer(config.renderer)
        perception = build_perception(
            config.perception, config.perception_params, int(config.torch_threads)
        )
        if config.method_config.uses_probabilities and not perception.provides_probabilities:
            raise ValueError(
                f"method {config.method!r} needs class probabilities, which perception "
                f"{config.perception!r} does not provide (label-only methods: {', '.join(label_only_methods())})"
            )
        # The one map builder (evaluation builds its method maps the same way): ``ground_truth``
        # maps the simulator's labels whatever the perception model is.
        main = TrackedMethod.build(
            config.method_config, config.perception, config.method_params, tuning=config.tuning
        )
        #: perception → calibration → projection → aggregation → detections (one object, one temperature).
        self.mapper = MapPipeline(perception, main, config.projection)
        self.actions = ACTION_TYPES.build(config.action_type, config=config.robot)
        if config.found_decision == "policy":
            self.actions = FoundAction(self.actions)
        self.action_space = self.actions.space()
        self.observation_type = OBSERVATIONS.build(config.observation, config=config)
        self.observation_space = self.observation_type.space()
        root = Path(config.dataset_dir) if config.dataset_dir else None
        self.episodes = load_split(config.split, str(root) if root else None)
        self._episodes_path = split_dir(config.split, root) / "episodes.json"
        self._checked: set[int] = set()
        if not self.episodes.episodes:
            raise ValueError(f"split {config.split!r} has no episodes")
        nav = NavGridConfig(
            cell_size=config.nav_cell_size,
            robot_radius=config.robot.radius,
            robot_height=config.robot.height,
        )
        self.library = SceneLibrary(root, nav)
        self._sim: Simulator | None = None
        self._assets: SceneAssets | None = None
        self._fields: OrderedDict[tuple[str, str], np.ndarray] = OrderedDict()
        self._episode: Episode | None = None
        self._task: ObjectNavTask | None = None
        self._scene_draws_left = 0
        self._needs_reset = True
        self._closed = False  # close() was called and no reset() since
        self._memo: OrderedDict[tuple[float, float, float], tuple] = OrderedDict()

    # ------------------------------------------------------------------ helpers
    @property
    def sim(self) -> Simulator:
        if self._sim is None or self._sim.closed:
            self._sim = Simulator(self.config.camera, self.renderer, self.config.culling)
            self._assets = None
        return self._sim

    @property
    def perception(self) -> Perception:
        """The perception model."""
        return self.mapper.perception

    @property
    def method_map(self) -> MethodMap:
        """The map of the env's own method (whose found decision ends its episodes)."""
        return self.mapper.main.map

    @property
    def main_method(self) -> TrackedMethod:
        """The env's own method, tracked (its map, detection counts and found decision)."""
        return self.mapper.main

    @property
    def tracked_methods(self) -> list[TrackedMethod]:
        """The env's own method, then those attached with :meth:`attach_methods`."""
        return self.mapper.methods

    def attach_methods(self, maps: Sequence[TrackedMethod]) -> None:
        """Ride further method maps along this env's frames (build them with
        :meth:`TrackedMethod.build <objnav_env.mapping.pipeline.TrackedMethod.build>`, as the env builds
        its own): each reads its cell stream of every step's perception and keeps its own map,
        detections and found decision, from the next ``reset`` on. Replaces earlier ones."""
        self.mapper.attach(list(maps))

    def detach_methods(self) -> None:
        """Drop the maps :meth:`attach_methods` added."""
        self.mapper.detach()

    def cells(self, stream: str) -> CellObservation:
        """The last frame's perception gathered at its map cells for one cell stream
        (:data:`~objnav_env.mapping.pipeline.STREAMS`: ``ground_truth``, ``labels``,
        ``calibrated``, ``uncalibrated``)."""
        self._check_started()
        return self.mapper.cells(stream)

    @property
    def detections(self) -> DetectionCounter:
        """#FP / #FN counts of the env's method."""
        return self.mapper.main.detections

    @property
    def geometry(self) -> GeometryMap:
        """Explored and occupied cells of the current scene's map."""
        assert self.mapper.geometry is not None, "reset() first"
        return self.mapper.geometry

    @property
    def map_grid(self) -> MapGrid:
        """The current scene's semantic map grid (world frame)."""
        assert self.mapper.grid is not None, "reset() first"
        return self.mapper.grid

    @property
    def pose(self) -> Pose2D:
        """The robot's pose (world frame, metres, radians)."""
        return self._pose

    @property
    def last_frame(self):
        """The :class:`~objnav_env.core.frame.Frame` rendered by the last reset or step."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._frame

    @property
    def task(self) -> ObjectNavTask:
        if self._task is None:
            raise RuntimeError("call reset() first")
        return self._task

    @property
    def assets(self) -> SceneAssets:
        if self._assets is None:
            raise RuntimeError("call reset() first")
        return self._assets

    def _choose_episode(self, options: dict | None) -> int:
        """The index of the episode to run next (from ``options`` or drawn)."""
        episodes = self.episodes.episodes
        options = options or {}
        unknown = set(options) - {"episode_index", "episode_id"}
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown)}; known: episode_index, episode_id"
            )
        if "episode_id" in options:
            for index, episode in enumerate(episodes):
                if episode.episode_id == options["episode_id"]:
                    return index
            raise ValueError(
                f"no episode with id {options['episode_id']!r} in split {self.config.split!r}"
            )
        if "episode_index" in options:
            index = options["episode_index"]
            if not isinstance(index, (int, np.integer)) or not 0 <= index < len(episodes):
                raise ValueError(
                    f"episode_index must be an int in [0, {len(episodes)}), got {index!r}"
                )
            return int(index)
        repeat = self.config.scene_repeat
        if repeat > 1 and self._scene_draws_left > 0 and self._assets is not None:
            self._scene_draws_left -= 1
            same_scene = self.episodes.indices_by_scene[self._assets.scene.name]
            return int(same_scene[self.np_random.integers(len(same_scene))])
        self._scene_draws_left = repeat - 1
        return int(self.np_random.integers(len(episodes)))

    def _checked_episode(self, index: int) -> tuple[Episode, SceneAssets, np.ndarray]:
        """The episode, its scene's assets and distance field, checked against each other.

        Raises:
            SceneError: a bad scene file or an episode its scene cannot run; raised before
                anything of the env changes.
        """
        episode = self.episodes.episodes[index]
        assets = self.library.get(self.config.split, episode.scene)
        field = self._distance_field(episode, assets)
        if index not in self._checked:
            on_build_grid = (
                self.library.nav_config == NavGridConfig()
            )  # the grid episodes were made on
            check_episode(
                episode, index, self.episodes, assets, field, self._episodes_path, on_build_grid
            )
            self._checked.add(index)
        return episode, assets, field

    def _load_scene(self, assets: SceneAssets) -> None:
        sim = self.sim
        if self._assets is not None and self._assets.scene.name == assets.scene.name:
            return
        sim.load(assets.parts, assets.scene.lighting)
        self._assets = assets
        grid = assets.grid
        hi = (
            grid.origin[0] + grid.shape[1] * grid.cell_size,
            grid.origin[1] + grid.shape[0] * grid.cell_size,
        )
        self.mapper.set_scene(
            MapGrid.covering(grid.origin, hi, self.config.cell_size, self.config.task.found_disk),
            sim.intrinsics,
        )
        self._memo.clear()

    def _distance_field(self, episode: Episode, assets: SceneAssets) -> np.ndarray:
        key = (episode.scene, episode.target)
        if key not in self._fields:
            self._fields[key] = goal_distance_field(assets.grid, self.episodes.goals_of(episode))
            while len(self._fields) > _FIELD_CACHE:
                self._fields.popitem(last=False)
        return self._fields[key]

    def _target_boxes(self, episode: Episode) -> dict[int, tuple[int, int, int, int]]:
        footprints = self.assets.footprints
        cell = self.assets.grid.cell_size
        return {
            i: footprint_box(footprints[i], cell, self.map_grid, 0.1)
            for i in episode.goal_ids
            if i in footprints
        }

    @property
    def last_cells(self) -> CellObservation:
        """The :class:`~objnav_env.mapping.projection.CellObservation` of the last frame, gathered
        as the env's method saw it (and ``last_projection``: before gathering)."""
        self._check_started()
        return self.mapper.cells(self.mapper.main.stream)

    @property
    def last_projection(self) -> CellObservation:
        self._check_started()
        return self.mapper.last_perceived.projected

    @property
    def last_perception(self) -> PerceptionOutput:
        """The :class:`~objnav_env.perception.base.PerceptionOutput` of the last frame."""
        self._check_started()
        return self.mapper.last_perceived.output

    @property
    def last_instances(self) -> np.ndarray:
        """(N,) GT instance id at each cell of :attr:`last_cells`."""
        self._check_started()
        return self.mapper.last_instances

    def _check_started(self) -> None:
        if self._episode is None:
            raise RuntimeError("call reset() first")

    @property
    def last_motion(self) -> tuple[Motion, bool]:
        """The motion commanded by the last step and whether it collided."""
        return self._last_motion

    def planner_view(self, with_belief: bool = False) -> PlannerView:
        """What a planner without privileged information may read now: the env's own map
        (geometry and the method's target cells), the pose and the last collision; with
        ``with_belief`` also the method's accepted / candidate / rejected target cells."""
        return PlannerView(
            self.map_grid,
            self.geometry.occupied,
            self.geometry.explored,
            self.method_map.target_mask(),
            self.pose,
            self.last_motion[1],
            self.config.robot,
            self.config.task.found_radius,
            self.method_map.belief() if with_belief else None,
        )

    @property
    def steps(self) -> int:
        """Steps taken in this episode (0 right after reset)."""
        return self._steps

    @property
    def path_length(self) -> float:
        """Distance travelled in this episode, metres."""
        return self._path_length

    def _perceive(self) -> tuple[Frame, Perceived]:
        """Render, perceive and project the current pose, reusing the work for a pose seen
        exactly before in this scene (the renderer is deterministic; perception only if
        the model is)."""
        pose = self._pose
        key = (round(pose.x, 9), round(pose.y, 9), round(pose.yaw, 9))
        if key in self._memo:
            self._memo.move_to_end(key)
            frame, projected, perceived = self._memo[key]
            return frame, perceived or self.mapper.perceive(frame, projected)
        frame = self.sim.render(pose.x, pose.y, pose.yaw)
        perceived = self.mapper.perceive(frame)
        self._memo[key] = (
            frame,
            perceived.projected,
            perceived if self.perception.deterministic else None,
        )
        while len(self._memo) > _POSE_MEMO:
            self._memo.popitem(last=False)
        return frame, perceived

    def _observe(self) -> dict[str, np.ndarray]:
        self._frame, perceived = self._perceive()
        self.mapper.update(self._frame, perceived, self._path_length)
        return self.observation_type.observe(self)

    def _info(
        self,
        collided: bool = False,
        found: bool = False,
        reward_terms: dict[str, float] | None = None,
        found_rule: bool = False,
    ) -> dict[str, Any]:
        """This step's ``info`` (the same keys at reset and at every step; see :mod:`objnav_env.envs.info`)."""
        episode = self._episode
        assert episode is not None
        if reward_terms is None:  # reset: no reward yet, the terms' names with zeros
            reward_terms = dict.fromkeys(
                self.task.reward(self._distance, self._distance, False, False), 0.0
            )
        metrics = self.episode_metrics()
        numeric = {key: value for key, value in metrics.items() if key not in TEXT_KEYS}
        info = {
            "episode_id": episode.episode_id,
            "scene": episode.scene,
            "target": episode.target,
            "renderer": self.renderer,
            "pose": np.array([self._pose.x, self._pose.y, self._pose.yaw], dtype=np.float32),
            "steps": self._steps,
            "collided": collided,
            "found": found,
            "found_rule": found_rule,
            "reward_terms": reward_terms,
            **metrics,
            "is_success": bool(metrics["success"]),
            "metrics": numeric,
        }
        return numpy_typed(info)

    def episode_metrics(self) -> dict[str, float | str]:
        """The episode's metrics so far (frozen at the first found decision): ``success``,
        ``spl``, ``soft_spl``, ``distance_to_goal`` (m), ``found_false_positive``,
        ``found_false_negative``, ``path_length`` (m), ``false_detections`` (#FP),
        ``missed_detections`` (#FN), and the telemetry of
        :data:`~objnav_env.core.metrics.TELEMETRY_KEYS` (``first_seen``, ``decided_step``,
        ``accepted_category``, ...); Python floats (``accepted_category`` a string). Every
        ``info`` carries them too."""
        return self.mapper.main.metrics((self._pose.x, self._pose.y), self._path_length)

    # --------------------------------------------------------------------- API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._needs_reset = True  # until this reset has succeeded
        self._closed = False  # a reset after close() reopens the simulator (see close())
        episode, assets, field = self._checked_episode(self._choose_episode(options))
        self._load_scene(assets)
        self._episode = episode
        goals = self.episodes.goals_of(episode)
        self._task = ObjectNavTask(
            self.config.task,
            episode,
            goals,
            assets.grid,
            assets.footprints,
            assets.visibility_targets,
            self.sim.first_hit_instances,
            self.config.camera.mount_height,
            field,
        )
        self._pose = Pose2D(episode.start_position[0], episode.start_position[1], episode.start_yaw)
        self._path_length = 0.0
        self._steps = 0
        # A child generator: stochastic perception must not shift the env's own draws
        # (episode choice), so the same seed gives the same episodes with any perception.
        rng = np.random.default_rng(self.np_random.integers(2**63))
        self.mapper.reset(
            category_index(episode.target), self._target_boxes(episode), self._task, rng
        )
        self._distance = self._task.distance_to_goal((self._pose.x, self._pose.y))
        self._last_motion = (Motion(0.0, 0.0), False)
        self._needs_reset = False
        observation = self._observe()
        return observation, self._info(
            found_rule=self.method_map.found(
                (self._pose.x, self._pose.y), self.config.task.found_radius
            )
        )

    def step(self, action):
        if self._closed:
            raise EnvClosedError(
                "the env is closed: step() after close(); call reset() to start a new episode"
            )
        if self._needs_reset:
            raise RuntimeError("the episode has ended (or never started): call reset() first")
        policy_decides = isinstance(self.actions, FoundAction)
        # Both raise on a bad action before any state changes.
        motion, raised = (
            self.actions.decode(action) if policy_decides else (self.actions.motion(action), False)
        )
        task = self.task
        grid = self.assets.grid
        self._pose, collided, travelled = integrate(self._pose, motion, grid.is_free_xy)
        self._last_motion = (motion, bool(collided))
        self._steps += 1
        self._path_length += travelled
        observation = self._observe()
        previous, self._distance = (
            self._distance,
            task.distance_to_goal((self._pose.x, self._pose.y)),
        )
        xy = (self._pose.x, self._pose.y)
        if policy_decides:  # the rule is only reported
            rule = self.method_map.found(xy, self.config.task.found_radius)
            found = raised
            success = raised and self.mapper.main.raise_found(
                self._steps, xy, self._path_length, self.config.task.found_radius
            )
        else:
            found, success = self.mapper.main.check_found(
                self._steps, xy, self.config.task.found_radius, self._path_length
            )
            rule = found
        terms = task.reward(previous, self._distance, collided, success, found)
        terminated = bool(found and self.config.task.end_on_found)
        truncated = bool(not terminated and self._steps >= self.config.task.max_steps)
        info = self._info(bool(collided), bool(found), terms, bool(rule))
        self._needs_reset = terminated or truncated
        return observation, float(sum(terms.values())), terminated, truncated, info

    def get_keys_to_action(self) -> dict[str, object]:
        """Keyboard mapping for ``gymnasium.utils.play``: ``w`` forward, ``a`` / ``d`` turn left /
        right (continuous actions also ``wa`` / ``wd``); see ``examples/play.py``."""
        return self.actions.keys_to_action()

    def render(self) -> np.ndarray | None:
        """The camera, its semantic labels and the top-down map side by side (``rgb_array``).

        Returns:
            (H, 2W + H, 3) uint8 for ``render_mode="rgb_array"`` (None before the first
            reset); None with a Gymnasium warning when the env was made without a render mode.

        Raises:
            EnvClosedError: ``render_mode="rgb_array"`` and the env is closed.
        """
        if self.render_mode is None:
            env_id = "objnav_env:" + (self.spec.id if self.spec is not None else "ObjNav-v0")
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                f'e.g. gymnasium.make("{env_id}", render_mode="rgb_array")'
            )
            return None
        if self._closed:
            raise EnvClosedError(
                "the env is closed: render() after close(); call reset() to reopen it"
            )
        if self._episode is None:
            return None
        goal_ids = self._episode.goal_ids
        footprints = [self.assets.footprints[i] for i in goal_ids if i in self.assets.footprints]
        goal_cells = np.concatenate(footprints) if footprints else np.zeros((0, 2), np.int64)
        # Footprints live on the navigation grid; rescale to the map grid.
        scale = self.assets.grid.cell_size / self.map_grid.cell_size
        goal_cells = np.clip(
            (goal_cells * scale).astype(np.int64), 0, np.array(self.map_grid.shape) - 1
        )
        map_image = rendering.top_down(
            self.map_grid,
            self.method_map.labels(),
            self.geometry.explored,
            category_index(self._episode.target),
            (self._pose.x, self._pose.y, self._pose.yaw),
            goal_cells,
            self._frame.rgb.shape[0],
        )
        return rendering.composite(self._frame.rgb, self._frame.semantic, map_image)

    def close(self) -> None:
        """Disconnect the simulator; safe to call twice.

        ``step()`` and ``render()`` then raise :class:`EnvClosedError`; a ``reset()`` reopens
        the simulator and starts a new episode, as Gymnasium's own environments allow.
        """
        self._closed = True
        self._needs_reset = True
        if self._sim is not None:
            self._sim.close()
            self._sim = None
        self._assets = None
