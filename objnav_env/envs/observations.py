"""Observation types: each owns its space and builds observations from the env's state.

- ``camera`` (default): Habitat-style sensors: ``rgb``, ``depth``, ``gps``, ``compass``,
  ``objectgoal``; ``depth`` is float32 metres.
- ``camera_uint8_depth``: the same sensors with ``depth`` as an 8-bit image
  (:func:`depth_to_uint8`), which SB3's ``MultiInputPolicy`` routes to a CNN as it does ``rgb``.
- ``ego_maps``: what the learned search policy sees: ``local`` and ``global`` ego-centric
  map crops (uint8, channel-first, see :mod:`objnav_env.mapping.egomaps`) and ``task``, a
  float vector: the goal category one-hot (6), the last motion (forward distance as a
  fraction of the largest step, rotation as a fraction of the largest turn) and the
  collision flag of the last step. With ``ego_maps.frontier_hint`` it also carries the plan
  of a :class:`~objnav_env.mapping.frontier_planner.FrontierPlanner` run on the same map (6 more
  values: initial look-around flag, has-waypoint flag, cos and sin of the waypoint's
  bearing from the heading, its distance as a fraction of the lookahead, and whether it
  leads to a mapped target): classical exploration as a hint a learned policy may follow
  or overrule. With ``ego_maps.belief`` the crops show the method's belief (accepted,
  candidate and rejected target cells, uncertainty) and the hint is the plan of the
  uncertainty-aware :class:`~objnav_env.mapping.verifying_planner.VerifyingPlanner`, with a
  7th value: whether it is verifying a candidate (then, at a view point, the bearing values
  point at the candidate and the has-waypoint flag is 0). With ``ego_maps.direction_bins``
  = B it also has ``direction``: a one-hot over B equal bearing bins (bin 0 centred
  straight ahead, counting counter-clockwise) of the way the shortest path to the target
  leaves the agent (:meth:`~objnav_env.task.objectnav.ObjectNavTask.bearing_to_goal`),
  uniform at a view point. It is privileged, ground-truth information: the paper's agent
  learns to predict it with an auxiliary head and is shown it in a curriculum of training
  episodes (:mod:`objnav_env.agents.ppo.direction`), never at evaluation.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces

from objnav_env.core.categories import TARGET_CATEGORIES
from objnav_env.core.frame import Frame
from objnav_env.core.registry import Registry
from objnav_env.mapping.egomaps import EgoMapConfig, EgoMaps
from objnav_env.mapping.frontier_planner import FrontierPlanner, PlannerView
from objnav_env.mapping.geometry import GeometryMap
from objnav_env.mapping.grid import MapGrid
from objnav_env.mapping.methods.base import Belief, MethodMap
from objnav_env.mapping.verifying_planner import VerifyingPlanner
from objnav_env.sim.camera import CameraConfig
from objnav_env.task.objectnav import ObjectNavTask
from objnav_env.task.robot import Motion, Pose2D, RobotConfig, wrap_angle

#: |gps| bound, metres (apartments are far smaller).
GPS_RANGE = 100.0
#: Largest code of the 8-bit depth image (:func:`depth_to_uint8`): ``max_depth`` metres.
DEPTH_UINT8_MAX = 255

#: Length of the ``task`` vector of ``ego_maps`` (without / with the frontier hint).
TASK_VECTOR_SIZE = len(TARGET_CATEGORIES) + 3
HINT_SIZE = 6
#: Length of the hint of the belief variant (adds the verifying flag).
BELIEF_HINT_SIZE = 7


class ObservationSettings(Protocol):
    """The settings an observation type is built from (an :class:`~objnav_env.envs.config.EnvConfig`)."""

    camera: CameraConfig
    robot: RobotConfig
    ego_maps: EgoMapConfig


class ObservedEnv(Protocol):
    """What an observation type reads of the env's state (an :class:`~objnav_env.envs.ObjNavEnv`)."""

    @property
    def last_frame(self) -> Frame: ...

    @property
    def task(self) -> ObjectNavTask: ...

    @property
    def pose(self) -> Pose2D: ...

    @property
    def map_grid(self) -> MapGrid: ...

    @property
    def method_map(self) -> MethodMap: ...

    @property
    def geometry(self) -> GeometryMap: ...

    @property
    def last_motion(self) -> tuple[Motion, bool]: ...

    @property
    def steps(self) -> int: ...

    def planner_view(self, with_belief: bool = False) -> PlannerView: ...


class ObservationType(Protocol):
    """Builds one kind of observation for an env (HighwayEnv-style: it owns its space)."""

    def space(self) -> spaces.Space:
        """The observation space."""

    def observe(self, env: ObservedEnv) -> dict[str, np.ndarray]:
        """The observation of the env's current state (never aliasing its buffers)."""


OBSERVATIONS: Registry[ObservationType] = Registry("observation")


@OBSERVATIONS.register("camera")
class CameraObservation:
    """Habitat ObjectNav sensors."""

    def __init__(self, config: ObservationSettings) -> None:
        self.camera = config.camera

    def space(self) -> spaces.Dict:
        camera = self.camera
        return spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (camera.height, camera.width, 3), np.uint8),
                "depth": spaces.Box(
                    0.0, camera.max_depth, (camera.height, camera.width, 1), np.float32
                ),
                "gps": spaces.Box(-GPS_RANGE, GPS_RANGE, (2,), np.float32),
                "compass": spaces.Box(-np.pi, np.pi, (1,), np.float32),
                "objectgoal": spaces.Discrete(len(TARGET_CATEGORIES)),
            }
        )

    def observe(self, env: ObservedEnv) -> dict[str, Any]:
        frame, episode, pose = env.last_frame, env.task.episode, env.pose
        dx, dy = pose.x - episode.start_position[0], pose.y - episode.start_position[1]
        c, s = np.cos(episode.start_yaw), np.sin(episode.start_yaw)
        return {
            "rgb": frame.rgb.copy(),  # observations never alias the env's frame
            "depth": frame.depth[:, :, None].copy(),
            "gps": np.array([c * dx + s * dy, -s * dx + c * dy], dtype=np.float32),
            "compass": np.array([wrap_angle(pose.yaw - episode.start_yaw)], dtype=np.float32),
            "objectgoal": int(TARGET_CATEGORIES.index(episode.target)),
        }


def depth_to_uint8(depth: np.ndarray, max_depth: float) -> np.ndarray:
    """Metric depth as 8-bit codes: ``round(depth * 255 / max_depth)``, 0 = invalid.

    Args:
        depth: depth along the optical axis, metres, any shape; 0 where invalid (the
            camera's convention: closer than ``min_depth``, farther than ``max_depth`` or
            nothing hit).
        max_depth: the depth that maps to 255, metres (:attr:`CameraConfig.max_depth`).

    Returns:
        uint8 array of the same shape. A valid depth d (> 0) becomes
        ``clip(round(d * 255 / max_depth), 1, 255)``, so it never reads as invalid; decode
        with ``code * max_depth / 255`` metres (steps of ``max_depth / 255``, about 2 cm at
        the default 5 m).
    """
    depth = np.asarray(depth, dtype=np.float32)
    codes = np.clip(np.rint(depth * (DEPTH_UINT8_MAX / float(max_depth))), 1, DEPTH_UINT8_MAX)
    return np.where(depth > 0.0, codes, 0).astype(np.uint8)


@OBSERVATIONS.register("camera_uint8_depth")
class CameraUint8DepthObservation(CameraObservation):
    """Habitat ObjectNav sensors with an 8-bit depth image, for SB3's image extractors.

    The keys, spaces and frames of ``camera``, except ``depth``: ``Box(0, 255, (H, W, 1),
    uint8)``, channel-last like ``rgb``: code = ``round(depth_m * 255 / max_depth)`` along the
    optical axis (``max_depth`` of :class:`~objnav_env.sim.camera.CameraConfig`, 5 m by
    default; codes step by ``max_depth / 255`` m), 0 = invalid (closer than ``min_depth``,
    farther than ``max_depth`` or nothing hit); see :func:`depth_to_uint8`. SB3's
    ``is_image_space`` accepts it, so ``MultiInputPolicy``'s ``CombinedExtractor`` gives it a
    ``NatureCNN`` (which scales it by 1/255) instead of flattening it into an MLP.
    """

    def space(self) -> spaces.Dict:
        space = super().space()
        camera = self.camera
        space["depth"] = spaces.Box(0, DEPTH_UINT8_MAX, (camera.height, camera.width, 1), np.uint8)
        return space

    def observe(self, env: ObservedEnv) -> dict[str, Any]:
        observation = super().observe(env)
        observation["depth"] = depth_to_uint8(observation["depth"], self.camera.max_depth)
        return observation


def direction_bin(bearing: float, bins: int) -> int:
    """The bin of a bearing (radians from the heading, counter-clockwise) among ``bins``
    equal bins, bin 0 centred straight ahead."""
    width = 2 * np.pi / bins
    return int(np.floor((bearing + width / 2) / width)) % bins


def direction_one_hot(task: ObjectNavTask, pose: Pose2D, bins: int) -> np.ndarray:
    """One-hot (``bins``,) float32 of the shortest path's bearing from ``pose``; uniform where
    the task has no bearing (at a view point, or no path)."""
    world = task.bearing_to_goal((pose.x, pose.y))
    if world is None:
        return np.full(bins, 1.0 / bins, dtype=np.float32)
    vector = np.zeros(bins, dtype=np.float32)
    vector[direction_bin(wrap_angle(world - pose.yaw), bins)] = 1.0
    return vector


@OBSERVATIONS.register("ego_maps")
class EgoMapObservation:
    """Ego-centric map crops plus a task vector (for SB3's ``MultiInputPolicy``)."""

    def __init__(self, config: ObservationSettings) -> None:
        self.config: EgoMapConfig = config.ego_maps
        self.robot = config.robot
        self._maps: EgoMaps | None = None
        self.planner: FrontierPlanner | VerifyingPlanner | None = None
        if self.config.frontier_hint:
            self.planner = VerifyingPlanner() if self.config.belief else FrontierPlanner()

    @property
    def hint_size(self) -> int:
        if self.planner is None:
            return 0
        return BELIEF_HINT_SIZE if self.config.belief else HINT_SIZE

    @property
    def task_size(self) -> int:
        return TASK_VECTOR_SIZE + self.hint_size

    def space(self) -> spaces.Dict:
        shape = (len(self.config.channels), self.config.pixels, self.config.pixels)
        keys = {
            "local": spaces.Box(0, 255, shape, np.uint8),
            "global": spaces.Box(0, 255, shape, np.uint8),
            "task": spaces.Box(-1.0, 1.0, (self.task_size,), np.float32),
        }
        if self.config.direction_bins:
            keys["direction"] = spaces.Box(0.0, 1.0, (self.config.direction_bins,), np.float32)
        return spaces.Dict(keys)

    def observe(self, env: ObservedEnv) -> dict[str, np.ndarray]:
        if self._maps is None or self._maps.grid is not env.map_grid:
            self._maps = EgoMaps(self.config, env.map_grid)
        method_map, geometry, pose = env.method_map, env.geometry, env.pose
        belief = (
            method_map.belief() if self.config.belief else None
        )  # read once: the crops and the hint share it
        target = None
        if belief is None:
            accepted_only = self.config.target_layer == "accepted"
            target = method_map.found_mask() if accepted_only else method_map.target_mask()
        crops = self._maps(
            (pose.x, pose.y, pose.yaw),
            geometry.explored,
            geometry.occupied,
            target,
            method_map.uncertainty() if self.config.uncertainty else None,
            belief,
        )
        task = np.zeros(self.task_size, dtype=np.float32)
        task[TARGET_CATEGORIES.index(env.task.episode.target)] = 1.0
        motion, collided = env.last_motion
        largest_step = max(
            self.robot.max_linear_speed * self.robot.step_duration, self.robot.forward_step
        )
        largest_turn = np.deg2rad(
            max(
                self.robot.max_angular_speed_deg * self.robot.step_duration,
                self.robot.turn_angle_deg,
            )
        )
        motion_at = TASK_VECTOR_SIZE - 3
        task[motion_at] = np.clip(motion.distance / largest_step, 0.0, 1.0)
        task[motion_at + 1] = np.clip(motion.rotation / largest_turn, -1.0, 1.0)
        task[motion_at + 2] = float(collided)
        if self.planner is not None:
            task[TASK_VECTOR_SIZE:] = self._hint(env, belief)
        observation = {"local": crops["local"], "global": crops["global"], "task": task}
        if self.config.direction_bins:
            observation["direction"] = direction_one_hot(env.task, pose, self.config.direction_bins)
        return observation

    def _hint(self, env: ObservedEnv, belief: Belief | None) -> np.ndarray:
        """The planner's plan for this step, as :attr:`hint_size` values in [-1, 1]
        (the verifying planner reads ``belief``, this step's belief of the crops)."""
        assert self.planner is not None
        if env.steps == 0:
            self.planner.reset()
        plan = self.planner.step(replace(env.planner_view(), belief=belief))
        hint = np.zeros(self.hint_size, dtype=np.float32)
        hint[0] = float(plan.look_around)
        pose = env.pose
        point = plan.waypoint if plan.waypoint is not None else plan.look_at
        if point is not None:
            dx, dy = point[0] - pose.x, point[1] - pose.y
            bearing = wrap_angle(float(np.arctan2(dy, dx)) - pose.yaw)
            hint[2:4] = (np.cos(bearing), np.sin(bearing))
        if plan.waypoint is not None:
            hint[1] = 1.0
            hint[4] = min(np.hypot(dx, dy) / self.planner.config.lookahead, 1.0)
            hint[5] = float(plan.seeking_target and not plan.verifying)
        if self.config.belief:
            hint[6] = float(plan.verifying)
        return hint
