"""Camera settings: plain data, importable without pybullet (the env's config reads them)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from objnav_env.core.frame import CameraIntrinsics

#: Renderer names (``EnvConfig.renderer``): ``"auto"`` (``"gl"`` where an OpenGL context can be
#: made, else ``"tiny"`` with a warning), the one-pass OpenGL renderer, pybullet's CPU
#: TinyRenderer (the reference) and pybullet's eglRenderer plugin.
RENDERER_NAMES: tuple[str, ...] = ("auto", "gl", "tiny", "egl")


@dataclass(frozen=True)
class CameraConfig:
    """The robot's RGB-D camera.

    Attributes:
        width: image width, pixels.
        height: image height, pixels.
        hfov_deg: horizontal field of view, degrees.
        pitch_deg: camera pitch, degrees (negative looks down).
        mount_height: optical centre above the floor, metres.
        min_depth: depth below this is invalid (reported as 0), metres.
        max_depth: depth above this is invalid (reported as 0), metres.
        shadows: let the renderer cast shadows (slower).
    """

    width: int = 160
    height: int = 120
    hfov_deg: float = 79.0
    pitch_deg: float = -20.0
    mount_height: float = 0.88
    min_depth: float = 0.5
    max_depth: float = 5.0
    shadows: bool = False

    def __post_init__(self) -> None:
        if not (8 <= self.width <= 4096 and 8 <= self.height <= 4096):
            raise ValueError(
                f"camera resolution must be within 8..4096 pixels, got {self.width}x{self.height}"
            )
        if not (1.0 <= self.hfov_deg <= 170.0):
            raise ValueError(f"hfov_deg must be in [1, 170], got {self.hfov_deg}")
        if not (0.0 < self.min_depth < self.max_depth):
            raise ValueError(
                f"need 0 < min_depth < max_depth, got {self.min_depth}, {self.max_depth}"
            )

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return CameraIntrinsics.from_hfov(self.width, self.height, np.deg2rad(self.hfov_deg))
