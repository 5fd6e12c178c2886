"""Appearance domains: a seeded, graded shift away from the apartments the agent is evaluated in.

The paper's perception networks were trained on other datasets (SUN RGB-D, Hypersim, ADE20k)
and deployed zero-shot in HM3D. :class:`DomainShift` gives this suite the same regime: a
*source* domain for perception training data that differs from the *target* domain (the
generator's own output, every split the agent runs in) in ways a network cannot simply
interpolate over:

- **palette**: every colour (objects, floors, walls) is hue-rotated and its saturation
  scaled, so the source's colour statistics are not the target's;
- **textures**: each surface's texture is swapped, with probability ``strength / 2``, for
  another from the shift's own permutation of the texture set;
- **lighting**: harsher light (less ambient, more diffuse and specular, stronger tint);
- **furniture shapes**: the source shows only shape variant 0 of each category (the
  target's other variants are never seen in training), stretched or squashed in height by
  up to ``35 % · strength`` (shapes the target never shows);
- **camera** (applied to rendered frames by ``pipelines.render_frames``): exposure gain,
  gamma, sensor noise on RGB and multiplicative noise on depth.

``strength`` is the one knob: 0 leaves everything exactly as generated (the in-domain
regime), 1 is the shipped source domain, up to 2 for sweeps. ``seed`` draws the shift's own
choices (hue direction, texture permutation, per-object stretches) from a generator of its
own, so the apartment generator's random streams are untouched.

By default the hue direction is drawn per apartment and the camera's exposure and gamma per
frame, so the source domain is *diverse*: a network trained on it sees the target's colours
bracketed on both sides. ``systematic=True`` makes it one consistent other dataset, as a real
one is (one camera response, one colour cast): the hue turns one way in every apartment and
every frame has the same exposure and gamma, both at their full size for the strength (sensor
noise stays per frame). Every other draw is the same as the diverse shift's.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, replace

import numpy as np

from objnav_env.scene.spec import TEXTURES, Appearance, Lighting, Scene

#: Largest hue rotation, degrees, at strength 1.
HUE_ROTATION_DEG = 55.0
#: Largest relative height stretch of a source-domain object, at strength 1.
HEIGHT_STRETCH = 0.35


@dataclass(frozen=True)
class DomainShift:
    """How far a source appearance domain lies from the target domain.

    Attributes:
        strength: 0 (the target domain itself) to 2; 1 is the shipped source domain.
        seed: seed of the shift's own random choices.
        systematic: one hue direction for every apartment and one exposure and gamma for
            every frame, instead of drawn per apartment and per frame.
    """

    strength: float = 0.0
    seed: int = 0
    systematic: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.strength, bool) or not 0.0 <= float(self.strength) <= 2.0:
            raise ValueError(f"DomainShift strength must be in [0, 2], got {self.strength!r}")
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, (int, np.integer))
            or self.seed < 0
        ):
            raise ValueError(f"DomainShift seed must be a non-negative integer, got {self.seed!r}")
        if not isinstance(self.systematic, bool):
            raise ValueError(f"DomainShift systematic must be a bool, got {self.systematic!r}")

    @property
    def active(self) -> bool:
        return self.strength > 0.0

    def rng(self, *keys: int) -> np.random.Generator:
        """The shift's generator for one purpose (``keys``: e.g. a scene seed)."""
        return np.random.default_rng([int(self.seed), 911, *map(int, keys)])

    @property
    def _direction(self) -> float:
        """The systematic shift's one sign (±1), drawn from the seed."""
        return 1.0 if self.rng(0).random() < 0.5 else -1.0

    @property
    def camera(self) -> tuple[float, float] | None:
        """The systematic shift's one camera as (exposure, gamma) draws in [-1, 1]: full
        offsets in the seed's direction (darker and a higher gamma, or brighter and a lower
        one); None for the diverse shift, whose camera is drawn per frame."""
        if not self.systematic:
            return None
        return (self._direction, -self._direction)

    # ------------------------------------------------------------------ appearance
    def _texture_map(self) -> dict[str, str]:
        order = list(TEXTURES)
        shuffled = [str(name) for name in self.rng(1).permutation(order)]
        return dict(zip(order, shuffled))

    def color(
        self, color: tuple[float, float, float], hue_sign: float
    ) -> tuple[float, float, float]:
        """A colour moved into the source palette (RGB in [0, 1])."""
        h, lightness, s = colorsys.rgb_to_hls(*color)
        h = (h + hue_sign * self.strength * HUE_ROTATION_DEG / 360.0) % 1.0
        s = min(1.0, s * (1.0 + 0.6 * self.strength))
        lightness = min(1.0, max(0.0, 0.5 + (lightness - 0.5) * (1.0 + 0.3 * self.strength)))
        return tuple(
            round(float(c), 3) for c in np.clip(colorsys.hls_to_rgb(h, lightness, s), 0.03, 1.0)
        )  # type: ignore[return-value]

    def appearance(
        self, appearance: Appearance, hue_sign: float, rng: np.random.Generator
    ) -> Appearance:
        texture = appearance.texture
        if rng.random() < min(1.0, self.strength / 2.0):
            texture = self._texture_map()[texture]
        return replace(appearance, color=self.color(appearance.color, hue_sign), texture=texture)

    def lighting(self, lighting: Lighting) -> Lighting:
        s = self.strength
        tint = np.asarray(lighting.color)
        color = np.clip(1.0 + (tint - 1.0) * (1.0 + 2.0 * s), 0.0, 1.0)
        return replace(
            lighting,
            color=tuple(round(float(c), 3) for c in color),
            ambient=round(float(np.clip(lighting.ambient * (1.0 - 0.35 * s), 0.05, 1.0)), 3),
            diffuse=round(float(np.clip(lighting.diffuse * (1.0 + 0.8 * s), 0.0, 1.0)), 3),
            specular=round(float(np.clip(lighting.specular + 0.15 * s, 0.0, 1.0)), 3),
        )

    # ----------------------------------------------------------------------- scene
    def apply(self, scene: Scene) -> Scene:
        """The scene moved into the source domain (the same scene when not active).

        Geometry that placement relied on is kept: footprints (x, y sizes) and poses are
        unchanged; only heights, shape variants and appearance move.
        """
        if not self.active:
            return scene
        rng = self.rng(2, scene.seed)
        hue_sign = 1.0 if rng.random() < 0.5 else -1.0
        if self.systematic:
            hue_sign = self._direction
        objects = []
        for obj in scene.objects:
            appearance = self.appearance(obj.appearance, hue_sign, rng)
            size, mesh = obj.size, obj.mesh
            if obj.category != "door_frame" and mesh.kind == "procedural":
                stretch = 1.0 + HEIGHT_STRETCH * min(self.strength, 1.5) * float(
                    rng.uniform(-1.0, 1.0)
                )
                size = (size[0], size[1], round(size[2] * stretch, 3))
                if rng.random() < min(1.0, self.strength):
                    mesh = replace(mesh, variant=0)
            objects.append(replace(obj, appearance=appearance, size=size, mesh=mesh))
        rooms = tuple(
            replace(room, floor=self.appearance(room.floor, hue_sign, rng)) for room in scene.rooms
        )
        walls = tuple(
            replace(wall, appearance=self.appearance(wall.appearance, hue_sign, rng))
            for wall in scene.walls
        )
        return replace(
            scene,
            objects=tuple(objects),
            rooms=rooms,
            walls=walls,
            lighting=self.lighting(scene.lighting),
        )
