"""Low-level control shared by the classical policies: heading errors and velocity commands."""

from __future__ import annotations

import numpy as np

from objnav_env.task.robot import (
    ActionType,
    ContinuousAction,
    DiscreteAction,
    FoundAction,
    Pose2D,
    RobotConfig,
    wrap_angle,
)


def heading_error(pose: Pose2D, point: np.ndarray) -> float:
    """Angle from the robot's heading to world ``point`` (m), radians in [-pi, pi)."""
    return wrap_angle(float(np.arctan2(point[1] - pose.y, point[0] - pose.x)) - pose.yaw)


def command(
    actions: ActionType, config: RobotConfig, error: float, distance: float
) -> int | np.ndarray:
    """Turn in place by ``error`` (rad), or drive ``distance`` metres along an arc whose chord
    points at the waypoint (an arc turning by 2e has its chord at e); discrete action
    types get the nearest of forward / left / right. With a found action type, the command
    is its motion part's (it never raises the found decision)."""
    if isinstance(actions, FoundAction):
        return actions.with_found(command(actions.base, config, error, distance), False)
    if isinstance(actions, DiscreteAction):
        if distance > 0 and abs(error) < np.deg2rad(config.turn_angle_deg) / 2:
            return DiscreteAction.FORWARD
        return DiscreteAction.TURN_LEFT if error > 0 else DiscreteAction.TURN_RIGHT
    assert isinstance(actions, ContinuousAction), (
        f"unsupported action type {type(actions).__name__}"
    )
    max_turn = np.deg2rad(config.max_angular_speed_deg) * config.step_duration
    max_distance = config.max_linear_speed * config.step_duration
    rotation = 2.0 * error if distance > 0 else error
    angular = float(np.clip(rotation / max_turn, -1.0, 1.0))
    linear = float(np.clip(distance / max_distance, 0.0, 1.0)) * 2.0 - 1.0
    return np.array([linear, angular], dtype=np.float32)
