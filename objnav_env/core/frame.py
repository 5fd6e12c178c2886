"""Camera frames: what the simulator renders and everything downstream consumes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a ``width`` × ``height`` image, in pixels.

    The camera frame is x right, y down, z forward (OpenCV convention).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_rad: float) -> CameraIntrinsics:
        """Square pixels, principal point at the image centre."""
        fx = (width / 2.0) / np.tan(hfov_rad / 2.0)
        return cls(width, height, fx, fx, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def vfov_rad(self) -> float:
        """Vertical field of view, radians."""
        return float(2.0 * np.arctan((self.height / 2.0) / self.fy))


@dataclass(frozen=True)
class CameraPose:
    """Pose of the camera in the world frame.

    Attributes:
        position: (x, y, z) of the optical centre, metres, world frame (z up).
        yaw: heading about +z, radians, counter-clockwise from +x.
        pitch: elevation of the optical axis, radians (negative looks down).
    """

    position: tuple[float, float, float]
    yaw: float
    pitch: float


def camera_axes(yaw: float, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-frame unit vectors (3,) of the camera frame's axes: right (+x), down (+y) and
    forward (+z, the optical axis) of a camera heading ``yaw`` and pitched by ``pitch`` (radians).

    The one definition of the camera frame: rendering (view matrix), projection into the map
    and visibility culling all use it.
    """
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    return (
        np.array([sy, -cy, 0.0]),
        np.array([cy * sp, sy * sp, -cp]),
        np.array([cy * cp, sy * cp, sp]),
    )


@dataclass(frozen=True)
class Frame:
    """One rendered RGB-D + semantic frame.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float32 metric depth along the optical axis, metres; 0 where
            nothing was hit within the renderer's far plane.
        semantic: (H, W) uint8 ground-truth category index
            (:data:`objnav_env.core.categories.CATEGORIES`; 0 = void).
        instance: (H, W) int32 ground-truth object instance id (0 for void and for the
            floors and walls a scene describes as rooms and wall segments).
        pose: camera pose when rendered.
        intrinsics: camera intrinsics.
    """

    rgb: np.ndarray
    depth: np.ndarray
    semantic: np.ndarray
    instance: np.ndarray
    pose: CameraPose
    intrinsics: CameraIntrinsics
