"""The robot: a cylinder base with a camera mount, driven by velocity or discrete actions.

Motion is kinematic (unicycle model) and collision-checked against the navigation
grid's clearance map at 2 cm intervals: a step that would touch an obstacle stops
at the last collision-free point and reports a collision. Turning in place never
collides (the base is a cylinder).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from objnav_env.core.registry import Registry
from objnav_env.core.validation import check_number

#: Longest straight move between two collision checks, metres.
_CHECK_SPACING = 0.02


@dataclass(frozen=True)
class RobotConfig:
    """Robot body and motion limits.

    Attributes:
        radius: base radius, metres.
        height: base height (obstacles below this block it), metres.
        max_linear_speed: metres per second (paper: 0.25).
        max_angular_speed_deg: degrees per second (paper: 30).
        step_duration: seconds per env step (paper: 1).
        forward_step: metres moved by the discrete ``forward`` action (Habitat: 0.25).
        turn_angle_deg: degrees turned by the discrete turn actions (Habitat: 30).
    """

    radius: float = 0.18
    height: float = 0.9
    max_linear_speed: float = 0.25
    max_angular_speed_deg: float = 30.0
    step_duration: float = 1.0
    forward_step: float = 0.25
    turn_angle_deg: float = 30.0

    def __post_init__(self) -> None:
        for name in (
            "radius",
            "height",
            "max_linear_speed",
            "max_angular_speed_deg",
            "step_duration",
        ):
            check_number(f"RobotConfig.{name}", getattr(self, name), 1e-6, 1e4)


@dataclass(frozen=True)
class Pose2D:
    """Robot base pose: world (x, y) in metres and heading ``yaw`` in radians (CCW from +x)."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Motion:
    """What one action asks of the base over one step: metres forward along an arc,
    radians turned, both spread evenly over the step."""

    distance: float
    rotation: float


class ActionType:
    """Protocol of an action type: it owns its space and turns actions into motions."""

    name: str

    def space(self) -> spaces.Space:  # pragma: no cover - protocol
        raise NotImplementedError

    def motion(self, action: object) -> Motion:  # pragma: no cover - protocol
        raise NotImplementedError

    def keys_to_action(self) -> dict[str, object]:  # pragma: no cover - protocol
        """Keyboard keys (``w`` forward, ``a``/``d`` turn; combinations as strings) → actions,
        for ``gymnasium.utils.play``."""
        raise NotImplementedError

    #: The action to send while no key is pressed (None: there is none, play turn by turn).
    noop: object = None


ACTION_TYPES: Registry[ActionType] = Registry("action type")


@ACTION_TYPES.register("continuous")
class ContinuousAction(ActionType):
    """The paper's velocity action, normalised to ``Box(-1, 1, (2,), float32)``.

    ``action[0]`` maps linearly onto the linear speed ``[0, max_linear_speed]``
    (-1 → standing, +1 → full speed); ``action[1]`` onto the angular speed
    ``[-max, +max]`` (positive turns left, counter-clockwise). Values outside
    [-1, 1] are clipped; NaN or infinite values raise ``ValueError``.
    """

    name = "continuous"

    def __init__(self, config: RobotConfig) -> None:
        self.config = config

    def space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def motion(self, action: object) -> Motion:
        try:
            values = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"continuous action must be two numbers in [-1, 1], got {action!r}"
            ) from None
        if values.shape != (2,):
            raise ValueError(f"continuous action must have shape (2,), got {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"continuous action must be finite, got {values.tolist()}")
        linear, angular = np.clip(values, -1.0, 1.0)
        speed = (linear + 1.0) / 2.0 * self.config.max_linear_speed
        turn_rate = angular * np.deg2rad(self.config.max_angular_speed_deg)
        return Motion(
            float(speed * self.config.step_duration), float(turn_rate * self.config.step_duration)
        )

    def keys_to_action(self) -> dict[str, object]:
        def action(linear: float, angular: float) -> np.ndarray:
            return np.array([linear, angular], dtype=np.float32)

        return {
            "w": action(1.0, 0.0),
            "a": action(-1.0, 1.0),
            "d": action(-1.0, -1.0),
            "aw": action(1.0, 0.5),
            "dw": action(1.0, -0.5),
        }

    @property
    def noop(self) -> np.ndarray:  # type: ignore[override]
        return np.array([-1.0, 0.0], dtype=np.float32)  # standing still


@ACTION_TYPES.register("discrete")
class DiscreteAction(ActionType):
    """Habitat's discrete actions: ``0`` forward, ``1`` turn left, ``2`` turn right."""

    name = "discrete"
    FORWARD, TURN_LEFT, TURN_RIGHT = 0, 1, 2

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        turn = np.deg2rad(config.turn_angle_deg)
        self._motions = {
            self.FORWARD: Motion(config.forward_step, 0.0),
            self.TURN_LEFT: Motion(0.0, turn),
            self.TURN_RIGHT: Motion(0.0, -turn),
        }

    def space(self) -> spaces.Discrete:
        return spaces.Discrete(3)

    def motion(self, action: object) -> Motion:
        try:
            values = np.asarray(action)
        except (TypeError, ValueError):  # e.g. ragged sequences
            raise ValueError(
                f"discrete action must be one integer in {{0, 1, 2}}, got {action!r}"
            ) from None
        if values.size != 1 or not np.issubdtype(values.dtype, np.integer):
            raise ValueError(f"discrete action must be one integer in {{0, 1, 2}}, got {action!r}")
        key = int(values.reshape(()))
        if key not in self._motions:
            raise ValueError(f"discrete action must be in {{0, 1, 2}}, got {key}")
        return self._motions[key]

    def keys_to_action(self) -> dict[str, object]:
        return {"w": self.FORWARD, "a": self.TURN_LEFT, "d": self.TURN_RIGHT}


#: Who raises the found decision: the method's found rule, or the policy (an extra action).
FOUND_DECISIONS: tuple[str, ...] = ("rule", "policy")


class FoundAction(ActionType):
    """An action type plus a *found* action: the policy raises the found decision itself.

    The paper's released env has the same option (``auto_found_action=False`` adds a third,
    stop dimension to the velocity action); Habitat's ``STOP`` is the discrete analogue.

    - continuous: ``Box(-1, 1, (3,), float32)``; ``action[:2]`` as
      :class:`ContinuousAction`, ``action[2] > 0`` raises the found decision;
    - discrete: ``Discrete(4)``; 0-2 as :class:`DiscreteAction`, ``3`` (:attr:`FOUND`) raises it.

    A found action does not move the robot: the decision is scored where it stands.

    Args:
        base: the motion action type (continuous or discrete).
    """

    FOUND = 3

    def __init__(self, base: ActionType) -> None:
        if not isinstance(base, (ContinuousAction, DiscreteAction)):
            raise ValueError(
                f"FoundAction extends the continuous or discrete action type, got {type(base).__name__}"
            )
        self.base = base
        self.name = f"{base.name}+found"

    def space(self) -> spaces.Space:
        if isinstance(self.base, DiscreteAction):
            return spaces.Discrete(4)
        return spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

    def decode(self, action: object) -> tuple[Motion, bool]:
        """The motion ``action`` asks for and whether it raises the found decision (which
        stands still); raises ``ValueError`` on a malformed action."""
        if isinstance(self.base, DiscreteAction):
            values = np.asarray(action)
            if (
                values.size == 1
                and np.issubdtype(values.dtype, np.integer)
                and int(values.reshape(())) == self.FOUND
            ):
                return Motion(0.0, 0.0), True
            return self.base.motion(action), False  # validates, with the base type's message
        try:
            values = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"continuous+found action must be three numbers in [-1, 1], got {action!r}"
            ) from None
        if values.shape != (3,) or not np.all(np.isfinite(values)):
            raise ValueError(
                f"continuous+found action must be three finite numbers, got {action!r}"
            )
        if values[2] > 0.0:
            return Motion(0.0, 0.0), True
        return self.base.motion(values[:2]), False

    def motion(self, action: object) -> Motion:
        return self.decode(action)[0]

    def found(self) -> object:
        """The action that raises the found decision (standing still)."""
        return self.with_found(0 if isinstance(self.base, DiscreteAction) else self.base.noop, True)

    def with_found(self, base_action: object, found: bool) -> object:
        """The action of this type for the base type's ``base_action``, raising the found
        decision if ``found`` (which replaces the motion)."""
        if isinstance(self.base, DiscreteAction):
            return self.FOUND if found else base_action
        values = np.asarray(base_action, dtype=np.float32).reshape(2)
        return np.array([values[0], values[1], 1.0 if found else -1.0], dtype=np.float32)

    def keys_to_action(self) -> dict[str, object]:
        keys = {
            key: self.with_found(action, False)
            for key, action in self.base.keys_to_action().items()
        }
        keys["f"] = self.found()
        return keys

    @property
    def noop(self) -> object:  # type: ignore[override]
        base = self.base.noop
        return None if base is None else self.with_found(base, False)


def motion_type(actions: ActionType) -> ActionType:
    """The motion part of an action type (the base of a :class:`FoundAction`)."""
    return actions.base if isinstance(actions, FoundAction) else actions


def integrate(
    pose: Pose2D, motion: Motion, is_free: Callable[[float, float], bool]
) -> tuple[Pose2D, bool, float]:
    """Drive along the arc of ``motion`` until done or blocked.

    Args:
        pose: start pose (world frame, metres, radians).
        motion: distance along the arc (metres) and total rotation (radians).
        is_free: whether a robot centred at world (x, y) touches nothing.

    Returns:
        The end pose, whether the motion was cut short by a collision, and the
        distance actually travelled (metres).
    """
    substeps = max(1, int(np.ceil(abs(motion.distance) / _CHECK_SPACING)))
    x, y, yaw = pose.x, pose.y, pose.yaw
    step_distance = motion.distance / substeps
    step_rotation = motion.rotation / substeps
    travelled = 0.0
    for _ in range(substeps):
        # Midpoint heading integrates the arc exactly enough at these step sizes.
        heading = yaw + step_rotation / 2.0
        nx, ny = x + step_distance * np.cos(heading), y + step_distance * np.sin(heading)
        if step_distance != 0.0 and not is_free(nx, ny):
            # Blocked: keep the rotation the action asked for, stop translating.
            return (
                Pose2D(float(x), float(y), wrap_angle(pose.yaw + motion.rotation)),
                True,
                travelled,
            )
        x, y, yaw = nx, ny, yaw + step_rotation
        travelled += abs(step_distance)
    return Pose2D(float(x), float(y), wrap_angle(yaw)), False, travelled


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)
