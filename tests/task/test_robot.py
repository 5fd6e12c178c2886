import numpy as np
import pytest

from objnav_env.task.robot import (
    ACTION_TYPES,
    ContinuousAction,
    DiscreteAction,
    Motion,
    Pose2D,
    RobotConfig,
    integrate,
)


def test_continuous_action_maps_to_paper_velocities():
    actions = ContinuousAction(RobotConfig())
    assert actions.motion([1.0, 0.0]) == Motion(0.25, 0.0)
    assert actions.motion([-1.0, 1.0]).distance == 0.0
    assert actions.motion([-1.0, 1.0]).rotation == pytest.approx(np.deg2rad(30))
    # Out-of-bounds values are clipped.
    assert actions.motion([5.0, -9.0]) == actions.motion([1.0, -1.0])


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [1.0], [[1.0, 0.0]]])
def test_continuous_action_rejects_bad_values(bad):
    with pytest.raises(ValueError):
        ContinuousAction(RobotConfig()).motion(bad)


def test_discrete_actions():
    actions = DiscreteAction(RobotConfig())
    assert actions.motion(0) == Motion(0.25, 0.0)
    assert actions.motion(np.int64(1)).rotation > 0
    assert actions.motion(np.array([2])).rotation < 0
    for bad in (3, -1, 1.5, "forward", None):
        with pytest.raises(ValueError):
            actions.motion(bad)


def test_action_type_registry_lists_names():
    assert set(ACTION_TYPES.names()) == {"continuous", "discrete"}
    with pytest.raises(ValueError, match="continuous"):
        ACTION_TYPES.get("teleport")


def test_integrate_straight_and_arc():
    pose, collided, travelled = integrate(Pose2D(0, 0, 0), Motion(1.0, 0.0), lambda x, y: True)
    assert not collided and travelled == pytest.approx(1.0)
    assert (pose.x, pose.y) == pytest.approx((1.0, 0.0))
    pose, _, _ = integrate(Pose2D(0, 0, 0), Motion(0.0, np.pi / 2), lambda x, y: True)
    assert (pose.x, pose.y, pose.yaw) == pytest.approx((0, 0, np.pi / 2))
    # An arc of length L turning by theta ends on the circle of radius L / theta.
    pose, _, _ = integrate(Pose2D(0, 0, 0), Motion(np.pi / 2, np.pi / 2), lambda x, y: True)
    assert (pose.x, pose.y) == pytest.approx((1.0, 1.0), abs=1e-3)


def test_integrate_stops_before_obstacle():
    pose, collided, travelled = integrate(Pose2D(0, 0, 0), Motion(1.0, 0.2), lambda x, y: x < 0.5)
    assert collided
    assert pose.x < 0.5 and travelled <= 0.5 + 1e-9
    assert pose.yaw == pytest.approx(0.2)  # the turn still happens


def test_robot_config_validation():
    with pytest.raises(ValueError, match="radius"):
        RobotConfig(radius=-1)
    with pytest.raises(ValueError, match="step_duration"):
        RobotConfig(step_duration=float("nan"))
